//! The wake model inside the network: the wake cones' pair inputs and the wake prior's
//! deficits (docs/wake-model.md §4–§7, as batched tensors), and the prior's own power.

use candle_core::{Result, Tensor};

use super::config::{Deflection, FeatureScale, ModelConfig, PriorThrust, WakeCone};
use super::layers::WakePrior;
use crate::wake::RotorAverage;

/// The prior's own power ([`PriorThrust::curve_power`]), as the wake simulator computes
/// power from the same deficit (docs/wake-model.md §3.2).
#[derive(Debug, Clone)]
pub(super) struct PriorPower {
    ws: FeatureScale,
    curve_ws: Vec<f64>,
    /// The power curve in units of its highest point, so that f32 keeps the hinges' sums
    /// exact.
    curve_power: Vec<f64>,
    /// The yaw feature's scale.
    degrees_per_unit: f64,
}

impl PriorThrust {
    /// Wind speeds (m/s; any shape) → the curve's ct there.
    fn ct(&self, ws: &Tensor) -> Result<Tensor> {
        interp(ws, &self.curve_ws, &self.curve_ct)
    }
}

impl PriorPower {
    /// From a config whose prior has `curve_power`; `None` otherwise.
    pub(super) fn new(cfg: &ModelConfig) -> Option<Self> {
        let cone = cfg.wake_cone.as_ref()?;
        let thrust = cone.prior_thrust()?;
        let power = thrust.curve_power.as_ref()?;
        let top = power.iter().fold(f64::MIN_POSITIVE, |a, p| a.max(*p));
        Some(PriorPower {
            ws: thrust.ws,
            curve_ws: thrust.curve_ws.clone(),
            curve_power: power.iter().map(|p| p / top).collect(),
            // The thrust sits in the prior, which sits in the deflection.
            degrees_per_unit: cone.deflection.as_ref()?.degrees_per_unit,
        })
    }

    /// The features x (B, N, F) and each turbine's rotor-averaged Niayifar deficit (B, N)
    /// → its power as a fraction of the free stream's (B, N): P(ws (1 − d) cos γ) / P(ws).
    pub(super) fn forward(&self, x: &Tensor, deficit: &Tensor) -> Result<Tensor> {
        let yaw = x.narrow(2, 2, 1)?.squeeze(2)?;
        let cos_yaw = (yaw * self.degrees_per_unit.to_radians())?.cos()?;
        let ws = ((x.narrow(2, 3, 1)?.squeeze(2)? * self.ws.scale)? + self.ws.mean)?;
        let speed = ws.mul(&(deficit.neg()? + 1.0)?)?.mul(&cos_yaw)?;
        let (xs, ys) = (&self.curve_ws, &self.curve_power);
        // The free stream's power is > 0 above cut-in, and every dataset is well above it.
        let reference = interp(&ws, xs, ys)?.maximum(1e-6)?;
        interp(&speed, xs, ys)?.div(&reference)
    }
}

/// Values t (any shape) → the curve (xs ascending, ys) at t, as `numpy.interp`: a sum of
/// one hinge per point, so a few elementwise ops on the tensor.
fn interp(t: &Tensor, xs: &[f64], ys: &[f64]) -> Result<Tensor> {
    let mut y = (t.zeros_like()? + ys[0])?;
    let mut slope_before = 0.0;
    for k in 0..xs.len() {
        let slope = match k + 1 < xs.len() {
            true => (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k]),
            false => 0.0, // clamped after the last point
        };
        if slope != slope_before {
            y = (y + ((t - xs[k])?.relu()? * (slope - slope_before))?)?;
        }
        slope_before = slope;
    }
    Ok(y)
}

/// Jiménez's β (docs/wake-model.md §5).
const JIMENEZ_BETA: f64 = 0.1;

impl Deflection {
    /// key yaw feature (B, N, N, 1) → the yaw in radians (B, N, N, 1).
    fn gamma(&self, yaw: &Tensor) -> Result<Tensor> {
        yaw * self.degrees_per_unit.to_radians()
    }

    /// The yaw γ (B, N, N, 1), dx ≥ 0 in D (B, N, N, 1) → the wake centre's crosswind
    /// offset in D (B, N, N, 1).
    fn centre(&self, gamma: &Tensor, dx: &Tensor) -> Result<Tensor> {
        jimenez_centre(gamma, dx, &(gamma.ones_like()? * self.thrust)?)
    }
}

/// [`Deflection::centre`] at each key's own unyawed thrust (broadcast to γ's shape).
fn jimenez_centre(gamma: &Tensor, dx: &Tensor, thrust: &Tensor) -> Result<Tensor> {
    let cos2 = gamma.cos()?.sqr()?;
    let alpha0 = ((cos2.sqr()? * gamma.sin()?)? * 0.5)?.broadcast_mul(thrust)?;
    let decay = ((dx * JIMENEZ_BETA)? + 1.0)?;
    // Positive yaw moves the wake to −crosswind (§5).
    alpha0.mul(dx)?.div(&decay)? * -1.0
}

/// The yawed rotor's thrust and Bastankhah's initial width for it (docs/wake-model.md §4.1).
struct YawedThrust {
    /// ct cos²γ (B, N, N, 1).
    ct: Tensor,
    /// ε = 0.2 √β in D, β from ct clipped at 0.899 (B, N, N, 1).
    epsilon: Tensor,
}

impl YawedThrust {
    /// The unyawed thrust (broadcast to γ's shape) and the yaw γ (B, N, N, 1).
    fn new(thrust: &Tensor, gamma: &Tensor) -> Result<Self> {
        let ct = gamma.cos()?.sqr()?.broadcast_mul(thrust)?;
        let root = (ct.minimum(crate::wake::CT_LIMIT_BETA)?.neg()? + 1.0)?.sqrt()?;
        let beta = (((&root + 1.0)? / &root)? * 0.5)?;
        Ok(YawedThrust {
            epsilon: (beta.sqrt()? * 0.2)?,
            ct,
        })
    }

    /// The wake's deficit as a fraction of the free stream, from its growth k·dx (D), the
    /// squared distances from the wake's centre to the query's rotor nodes cw² (D²; B, N, N,
    /// nodes), the nodes' weights (nodes) and the downwind mask:
    /// min(1, 2a(X)) Σ_p w_p exp(−½ cw_p²/σ²), σ = ε + k dx, X = ct / (8 σ²), a Madsen's
    /// polynomial. With k Niayifar's and a constant thrust, the wake simulator's with the
    /// same rotor average.
    fn deficit(
        &self,
        growth: &Tensor,
        cw2: &Tensor,
        weights: &Tensor,
        downwind: &Tensor,
    ) -> Result<Tensor> {
        let [c1, c2, c3] = crate::wake::MADSEN_A;
        let sigma2 = (growth + &self.epsilon)?.sqr()?;
        let x = (&self.ct / (&sigma2 * 8.0)?)?;
        let a = ((((&x * c3)? + c2)?.mul(&x)? + c1)?.mul(&x))?;
        let centre_line = (a * 2.0)?.minimum(1.0)?;
        let profile = (cw2.broadcast_div(&sigma2)? * -0.5)?
            .exp()?
            .broadcast_mul(weights)?
            .sum_keepdim(3)?;
        centre_line.mul(&profile)?.mul(downwind)
    }
}

/// The crosswind offset from the wake's centre (D; B, N, N, 1) → the squared distances from
/// it to each of the rotor average's nodes on the query's rotor (D²; B, N, N, nodes), and the
/// nodes' weights (nodes). The wakes and rotors share a hub height, so a node's vertical
/// offset is its own.
fn rotor_nodes(cross: &Tensor, average: RotorAverage) -> Result<(Tensor, Tensor)> {
    let nodes = average.nodes();
    let radius = 0.5; // in D
    let node = |f: fn(&(f64, f64, f64)) -> f64| {
        let v: Vec<f32> = nodes.iter().map(|n| f(n) as f32).collect();
        Tensor::from_vec(v, nodes.len(), cross.device())?.to_dtype(cross.dtype())
    };
    let across = (node(|n| n.0)? * radius)?;
    let up2 = (node(|n| n.1)? * radius)?.sqr()?;
    let cw2 = cross.broadcast_add(&across)?.sqr()?.broadcast_add(&up2)?;
    Ok((cw2, node(|n| n.2)?))
}

impl WakeCone {
    /// offset (B, N, N, 2), coordinate units, (downwind, crosswind), the key's features
    /// after its coordinates (B, N, N, F − 2: yaw, ws, TI) and the key mask (B, N) → the
    /// cones (B, N, N, spreads) and, with `prior`, each channel's wake deficit (B, N, N,
    /// prior channels).
    pub(super) fn forward(
        &self,
        offset: &Tensor,
        key: &Tensor,
        mask: Option<&Tensor>,
    ) -> Result<(Tensor, Option<Tensor>)> {
        let key_yaw = key.narrow(3, 0, 1)?;
        let d = (offset * self.diameters_per_unit)?;
        let dx = d.narrow(3, 0, 1)?;
        let downwind = dx.gt(0.0)?.to_dtype(dx.dtype())?;
        let dx = dx.relu()?;
        let dy = d.narrow(3, 1, 1)?;
        // The deflection and the key's yaw in radians.
        let deflected = match &self.deflection {
            Some(deflection) => Some((deflection, deflection.gamma(&key_yaw)?)),
            None => None,
        };
        let cross = match &deflected {
            Some((deflection, gamma)) => (&dy - deflection.centre(gamma, &dx)?)?,
            None => dy.clone(),
        };
        let dy2 = cross.sqr()?;
        // Each spread's growth k·dx, shared by its cone and its prior channel.
        let mut growths = self
            .spreads
            .iter()
            .map(|k| &dx * *k)
            .collect::<Result<Vec<_>>>()?;
        let cones = growths
            .iter()
            .map(|growth| {
                let sigma2 = (growth + 0.25)?.sqr()?;
                (dy2.div(&sigma2)? * -0.5)?.exp()?.mul(&downwind)
            })
            .collect::<Result<Vec<_>>>()?;
        // The prior sits in the deflection, for its thrust.
        let prior = deflected
            .as_ref()
            .and_then(|(d, gamma)| Some((d, gamma, d.prior.as_ref()?)));
        let deficits = match prior {
            Some((deflection, gamma, prior)) => {
                if let Some(channel) = &prior.niayifar {
                    // Validate: features ≥ 5, so the key's TI is its third after the coordinates.
                    let [a1, a2] = crate::wake::NIAYIFAR_K;
                    let ti = ((key.narrow(3, 2, 1)? * channel.ti.scale)? + channel.ti.mean)?;
                    growths.push(((ti * a1)? + a2)?.mul(&dx)?);
                }
                let mut averages = vec![RotorAverage::Centre];
                if prior.rotor_average {
                    averages.push(RotorAverage::Gq4x4);
                }
                let deficits_at = |thrust: &YawedThrust, cross: &Tensor, average, growth| {
                    let (cw2, weights) = rotor_nodes(cross, average)?;
                    thrust.deficit(growth, &cw2, &weights, &downwind)
                };
                let curve = prior.niayifar.as_ref().and_then(|n| n.thrust.as_ref());
                let (thrust, cross) = match curve {
                    None => (
                        YawedThrust::new(&(gamma.ones_like()? * deflection.thrust)?, gamma)?,
                        cross,
                    ),
                    Some(curve) => {
                        // The thrust sits in the Niayifar channel, the last growth.
                        let (average, growth) =
                            (averages[averages.len() - 1], &growths[growths.len() - 1]);
                        // Each key's free stream and yaw (B, 1, N, 1): rows are alike.
                        let ws = ((key.narrow(1, 0, 1)?.narrow(3, 1, 1)? * curve.ws.scale)?
                            + curve.ws.mean)?;
                        let cos_yaw = gamma.narrow(1, 0, 1)?.cos()?;
                        let mut speed = ws.clone();
                        for _ in 0..curve.passes {
                            let thrust = curve.ct(&(&speed * &cos_yaw)?)?;
                            let cross = (&dy - jimenez_centre(gamma, &dx, &thrust)?)?;
                            let pairs = deficits_at(
                                &YawedThrust::new(&thrust, gamma)?,
                                &cross,
                                average,
                                growth,
                            )?;
                            // (B, N, 1), squared-sum over keys → each turbine as a key (B, 1, N, 1)
                            let deficit = WakePrior::deficits(&pairs, mask)?;
                            speed = ws.mul(&(deficit.neg()? + 1.0)?.unsqueeze(1)?)?;
                        }
                        let thrust = curve.ct(&(&speed * &cos_yaw)?)?;
                        let cross = (&dy - jimenez_centre(gamma, &dx, &thrust)?)?;
                        (YawedThrust::new(&thrust, gamma)?, cross)
                    }
                };
                let mut deficits = Vec::new();
                for average in averages {
                    for growth in &growths {
                        deficits.push(deficits_at(&thrust, &cross, average, growth)?);
                    }
                }
                Some(Tensor::cat(&deficits, 3)?)
            }
            None => None,
        };
        Ok((Tensor::cat(&cones, 3)?, deficits))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surrogate::config::v80_thrust;
    use candle_core::Device;

    /// docs/wake-model.md §10's Jiménez δ for yaw 25° and ct 0.662139 (the V80's, reduced by
    /// cos²γ), at 1, 3, 5, 7 and 10 D: the closed form is within 0.5 % of PyWake's trapezoid.
    #[test]
    fn deflected_centre_follows_jimenez() -> Result<()> {
        let ct = 0.662139 / 25f64.to_radians().cos().powi(2);
        let deflection = Deflection {
            thrust: ct,
            degrees_per_unit: 30.0,
            prior: None,
        };
        let dx = [1.0, 3.0, 5.0, 7.0, 10.0];
        let pywake_m = [8.3894, 21.2810, 30.7311, 37.9596, 46.0970];
        let dev = Device::Cpu;
        let dx_t = Tensor::new(&dx.map(|v| v as f32), &dev)?.reshape((1, 1, 5, 1))?;
        let yaw = Tensor::full(25.0f32 / 30.0, (1, 1, 5, 1), &dev)?;
        let centre = deflection
            .centre(&deflection.gamma(&yaw)?, &dx_t)?
            .flatten_all()?
            .to_vec1::<f32>()?;
        for (c, want) in centre.iter().zip(pywake_m) {
            // Positive yaw: the wake moves to −crosswind.
            let got = -(*c as f64) * 80.0;
            assert!((got / want - 1.0).abs() < 5e-3, "{got} m against {want} m");
        }
        let unyawed = deflection.centre(&yaw.zeros_like()?, &dx_t)?;
        assert_eq!(unyawed.abs()?.max_all()?.to_scalar::<f32>()?, 0.0);
        Ok(())
    }

    /// The prior's ct curve reads the V80's tables as the wake simulator does, inside them
    /// and clamped outside.
    #[test]
    fn prior_thrust_reads_the_ct_curve_like_the_turbine() -> Result<()> {
        let v80 = crate::farm::turbine::Turbine::v80();
        let curve = v80_thrust(0);
        let ws: Vec<f32> = (0..600).map(|i| i as f32 * 0.05).collect();
        let t = Tensor::new(ws.as_slice(), &Device::Cpu)?;
        let ct = curve.ct(&t)?.to_vec1::<f32>()?;
        for (u, got) in ws.iter().zip(ct) {
            let want = v80.operating_point(*u as f64, 1.0).ct;
            assert!(
                (got as f64 - want).abs() < 1e-5,
                "{u} m/s: {got} against {want}"
            );
        }
        Ok(())
    }
}
