//! Particle–wall candidate list: for each particle (CSR rows by slot), the wall bodies
//! within reach, with the tangential history and per-step results beside them.

use super::list::NO_SLOT;
use crate::walls::analytic::AnalyticShape;
use crate::Vec3;
use rayon::prelude::*;

/// Candidate particle–wall contacts in CSR rows by particle slot.
#[derive(Clone, Debug, Default)]
pub struct WallList {
    /// Row of particle `i` is `row_start[i]..row_start[i+1]`.
    pub row_start: Vec<u32>,
    /// Particle slot of each entry (the row it belongs to).
    pub particle: Vec<u32>,
    /// Wall body index of each entry.
    pub wall: Vec<u16>,
    /// Tangential spring, m.
    pub spring: Vec<Vec3>,
    /// Whether the contact touched at the last step.
    pub touching: Vec<bool>,
    /// Force on the particle of the step, N.
    pub force: Vec<Vec3>,
    /// Torque on the particle of the step, N·m.
    pub torque: Vec<Vec3>,
    /// Pure couple on the particle (rolling resistance); the wall gets its opposite.
    pub couple: Vec<Vec3>,
    /// Contact point of the step, m.
    pub point: Vec<Vec3>,
    /// Normal force magnitude of the step, N.
    pub normal_force: Vec<f64>,
}

impl WallList {
    /// Number of entries.
    pub fn len(&self) -> usize {
        self.wall.len()
    }

    /// Whether there are no entries.
    pub fn is_empty(&self) -> bool {
        self.wall.is_empty()
    }

    /// Entry range of particle `i`.
    #[inline]
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.row_start[i] as usize..self.row_start[i + 1] as usize
    }

    /// Lists, for every particle, the walls whose surface is within
    /// `radius + reach + skin` of its centre.
    pub fn build(
        pos: &[Vec3],
        radius: &[f64],
        reach: &[f64],
        skin: f64,
        shapes: &[AnalyticShape],
    ) -> WallList {
        let rows: Vec<Vec<u16>> = (0..pos.len())
            .into_par_iter()
            .with_min_len(512)
            .map(|i| {
                let range = radius[i] + reach[i] + skin;
                shapes
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| {
                        s.nearest(pos[i], 2.0 * radius[i])
                            .is_some_and(|sp| sp.distance < range)
                    })
                    .map(|(w, _)| w as u16)
                    .collect()
            })
            .collect();
        let mut row_start = vec![0u32];
        let (mut particle, mut wall) = (Vec::new(), Vec::new());
        for (i, r) in rows.iter().enumerate() {
            for &w in r {
                particle.push(i as u32);
                wall.push(w);
            }
            row_start.push(wall.len() as u32);
        }
        let m = wall.len();
        WallList {
            row_start,
            particle,
            wall,
            spring: vec![Vec3::ZERO; m],
            touching: vec![false; m],
            force: vec![Vec3::ZERO; m],
            torque: vec![Vec3::ZERO; m],
            couple: vec![Vec3::ZERO; m],
            point: vec![Vec3::ZERO; m],
            normal_force: vec![0.0; m],
        }
    }

    /// Copies the history of persisting (particle, wall) contacts from `old`.
    pub fn carry_history_from(&mut self, old: &WallList, old_slot: &[u32]) {
        if old.is_empty() {
            return;
        }
        for k in 0..self.len() {
            let o = old_slot[self.particle[k] as usize];
            if o == NO_SLOT {
                continue;
            }
            let w = self.wall[k];
            if let Some(q) = old.row(o as usize).find(|&q| old.wall[q] == w) {
                if old.touching[q] {
                    self.spring[k] = old.spring[q];
                    self.touching[k] = true;
                }
            }
        }
    }
}
