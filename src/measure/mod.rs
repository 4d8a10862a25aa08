//! Measurements of a run: wall pressure on segments ([`pressure`]), arches over the outlet
//! ([`arch`]), the mean flow rate of a discharge ([`flow`]) and Janssen's column ([`janssen`]).

pub mod arch;
pub mod flow;
pub mod janssen;
pub mod pressure;
