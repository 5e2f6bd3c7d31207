//! Neighbour search: a uniform cell grid and a Verlet pair list with a skin, rebuilt when
//! the largest displacement since the last build exceeds half the skin (or every N steps,
//! the GFX mode), with contact history carried over to pairs that persist.

pub mod grid;
pub mod list;
pub mod order;
pub mod refresh;
pub mod walls;

use serde::{Deserialize, Serialize};

/// When the candidate lists are rebuilt.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum RebuildRule {
    /// When the largest particle displacement plus the largest wall displacement since
    /// the last build exceeds half the skin (never misses a contact).
    Displacement,
    /// Every N steps, as GFX does; can miss contacts when particles move more than half
    /// the skin in N steps (a warning is printed when that happens).
    Every(u32),
}

/// Neighbour-search settings.
#[derive(Clone, Copy, Debug, PartialEq, bevy_ecs::prelude::Resource)]
pub struct NeighbourSettings {
    /// Skin added to every cut-off, m.
    pub skin: f64,
    /// Rebuild rule.
    pub rule: RebuildRule,
}
pub mod system;
