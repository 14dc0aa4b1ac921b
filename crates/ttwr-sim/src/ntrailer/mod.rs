//! The N-trailer vehicle's runs: the closed loop of the cascade law on a chain of trailers
//! ([`run_chain`]) and its log ([`ChainMcapSink`]).

pub(crate) mod log;
pub(crate) mod run;

pub use log::{CHAIN_TOPIC, ChainMcapSink};
pub use run::{ChainRecord, ChainSink, ChainSummary, NullChainSink, run_chain};
