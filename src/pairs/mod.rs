//! Particle pairs: the neighbour list with its contact history ([`grid`]), the pair kernel that
//! makes every listed pair's contact force ([`kernel`]), and the pair loop's view of the world
//! ([`view`]).

pub(crate) mod block;
pub mod grid;
pub mod kernel;
pub mod view;
