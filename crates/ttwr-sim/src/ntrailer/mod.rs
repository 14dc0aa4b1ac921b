//! The N-trailer vehicle's runs: the closed loop of the cascade law on a chain of trailers
//! ([`run`]) and its log ([`log`]).

pub mod log;
pub mod run;
