//! Measurements of a run: wall pressure on segments ([`pressure`]), arches over the outlet
//! ([`arch`]; in 3-D domes, [`dome`]) and the mean flow rate of a discharge ([`flow`]).

pub mod arch;
#[cfg(dim3)]
pub mod dome;
pub mod flow;
pub mod pressure;
