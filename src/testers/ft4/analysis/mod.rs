//! The FT4's own analysis: flow energy (BFE, SE, energy gradient, a programme's cycles,
//! the means of a downward test), the blade sampler and the records of the bed it meets
//! and of particles wedged beside it, and the FT4 export CSV.
//!
//! Pure functions on plain data (and thin systems for the sampler and records), SI
//! units inside; mJ and mm only when reporting.

pub mod arrival;
pub mod cycles;
pub mod energy;
pub mod export;
pub mod gradient;
pub mod means;
pub mod sampler;
pub mod wedge;

pub use energy::{Ft4Error, Ft4Sample, IntervalEnergy, Traverse};
