//! What crosses the project's edges as files or bytes: the `wakesteer_msgs` messages
//! ([`msgs`]), MCAP recordings of them ([`record`]), flow-case files in PyWake's golden-case
//! schema ([`cases`]) and as CSV tables on one layout ([`case_series`]); and output folders
//! that appear whole or not at all ([`staged`]).

pub mod case_series;
pub mod cases;
pub mod msgs;
pub mod record;
pub mod staged;
