//! `wakesteer demo`: the plant and the controller in one process over loopback DDS, in
//! lockstep sim time, then the same wind with steering off.

use super::{run, run_plant};
use crate::control::config::NodeConfig;
use crate::error::{Error, Result};
use crate::plant::{Plant, PlantConfig};
use crate::simulate::ClosedLoop;

/// Runs the plant and the controller (in sim time) together over DDS until the plant's
/// duration has run, then the same wind with steering off. With the plant's lockstep on,
/// sim time waits at each control instant for the controller's decision.
pub async fn run_demo(mut node: NodeConfig, mut plant: PlantConfig) -> Result<ClosedLoop> {
    node.use_sim_time = true;
    if let Some(l) = &mut plant.lockstep {
        l.control_period = node.control_period;
    }
    plant.validate()?;
    let started = std::time::Instant::now();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let controller = tokio::spawn(run(node, async {
        let _ = stop_rx.await;
    }));
    let steered = run_plant(plant.clone(), async {
        let _ = tokio::signal::ctrl_c().await;
    })
    .await;
    let _ = stop_tx.send(());
    let session = controller.await.map_err(Error::ros("controller task"))??;
    let steered = steered?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let (layout, model) = plant.load_farm()?;
    let greedy = tokio::task::block_in_place(|| {
        Plant::new(&plant, &layout, model)?.run_open_loop(steered.rows)
    })?;
    Ok(ClosedLoop {
        steered,
        greedy,
        session,
        wall_seconds,
        lockstep: plant.lockstep.is_some(),
    })
}
