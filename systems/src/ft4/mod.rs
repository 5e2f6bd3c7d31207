//! FT4 rheometer analysis: flow energy, FT4 export files, LOWESS smoothing.
