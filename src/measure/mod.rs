//! Measurements of a run: wall pressure on segments ([`pressure`]), arches over the outlet
//! ([`arch`]) and the mean flow rate of a discharge ([`flow`]).

pub mod arch;
pub mod flow;
pub mod pressure;
