//! FT4 rheometer analysis: flow energy (BFE, SE, energy gradient), FT4 export files, LOWESS smoothing.
//!
//! Pure functions on plain data, SI units inside; mJ and mm only when reporting.

pub mod arrival;
pub mod cycles;
pub mod energy;
pub mod experiment;
pub mod gradient;
pub mod lowess;
pub mod means;
pub mod programme;
pub mod sampler;
pub mod wedge;

pub use energy::{Ft4Error, Ft4Sample, IntervalEnergy, Traverse};
