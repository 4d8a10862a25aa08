//! Measurements of a run: wall pressure on segments ([`pressure`]), arches over the outlet
//! ([`arch`]; in 3-D domes, [`dome`]), the mean flow rate of a discharge ([`flow`]) and
//! Janssen's column ([`janssen`]).

pub mod arch;
#[cfg(dim3)]
pub mod dome;
pub mod flow;
pub mod janssen;
pub mod pressure;
