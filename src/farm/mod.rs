//! The farm as data: turbine types ([`turbine`]), layouts of turbine ids and positions
//! ([`layout`]), and random layouts in PLayGen's styles ([`playgen`]).

pub mod layout;
pub mod playgen;
pub mod turbine;
