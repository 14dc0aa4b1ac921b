//! The N-trailer vehicle's runs: the closed loop of the cascade law on a chain of trailers
//! ([`run_chain`]), its log ([`ChainMcapSink`]) and the chain's message on `/ttwr/chain`
//! ([`CHAIN_MESSAGE`]).

pub(crate) mod log;
pub(crate) mod message;
pub(crate) mod run;

pub use log::ChainMcapSink;
pub use message::{CHAIN_FIELDS, CHAIN_MESSAGE, CHAIN_TOPIC, chain_values};
pub use run::{ChainRecord, ChainSink, ChainSummary, NullChainSink, run_chain};
