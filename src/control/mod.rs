//! Control: the deterministic control core ([`controller`]), its configuration file
//! ([`config`]), the session driver that clocks, schedules and records it ([`session`]), and
//! replay of recorded sessions ([`replay`]), and the offline dry run ([`dry_run`]). Nothing here knows DDS: the node, the dry run and
//! replay all drive the same [`session::Session`].

pub mod config;
pub mod controller;
pub mod dry_run;
pub mod replay;
pub mod session;

pub use controller::{
    ControlConfig, Controller, Counters, Draws, Exploration, Hysteresis, Output, Rejected,
    SpeedRamp, Steering, TableFile,
};
