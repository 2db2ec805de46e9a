//! wakesteer: a wind-farm wake-steering controller.
//!
//! The physics and models ([`turbine`], [`layout`], [`wake`]) know nothing of ROS; the
//! [`objective`] trait is the seam every optimiser and controller works through.

pub mod aep;
pub mod calibrate;
pub mod control;
pub mod dataset;
pub mod error;
pub mod farm;
pub mod io;
pub mod limits;
pub mod memory;
pub mod objective;
pub mod optimise;
pub mod plant;
pub mod plot;
pub mod report;
pub mod ros;
pub mod simulate;
pub mod site;
pub mod surrogate;
pub mod table;
pub mod wake;

pub use error::{Error, Result};
pub use objective::{FarmModel, FarmPower, WindCondition};
pub use wake::{RotorAverage, Variant, WakeModel};
