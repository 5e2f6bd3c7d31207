//! Particle–wall candidate list: for each particle (CSR rows by slot), the wall bodies
//! within reach, with the contact history and per-step results beside them.
//!
//! A particle may touch one body at several places (a mesh's concave corner): each
//! entry keeps up to [`MAX_WALL_CONTACTS`] contact histories, and a new contact takes
//! over the history of the previous step's contact with the nearest normal, so rolling
//! across a seam between triangles keeps the tangential spring.

use super::list::NO_SLOT;
use crate::walls::query::{sphere_wall_hits, WallHit, WallScratch, MAX_WALL_CONTACTS};
use crate::walls::PosedGeometry;
use crate::Vec3;
use rayon::prelude::*;

/// Tangential history of the contacts of one (particle, body) entry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallHistory {
    /// Contacts in use.
    pub count: u8,
    /// Contact normal of each (particle → wall).
    pub normal: [Vec3; MAX_WALL_CONTACTS],
    /// Tangential spring of each, m.
    pub spring: [Vec3; MAX_WALL_CONTACTS],
    /// Rolling spring `Mk` of the entry (the couple on the particle), N·m: the EPSD
    /// model's history, one per (particle, body) entry, kept while any contact lasts.
    pub rolling: Vec3,
}

impl WallHistory {
    /// The mean normal of the contacts in use (particle → wall; zero when none).
    #[inline]
    pub fn mean_normal(&self) -> Vec3 {
        match self.count {
            0 => Vec3::ZERO,
            1 => self.normal[0],
            c => self.normal[..c as usize]
                .iter()
                .copied()
                .sum::<Vec3>()
                .normalize_or_zero(),
        }
    }

    /// The spring of the previous contact whose normal is nearest `n` (within 60°) and
    /// not yet `taken`, marking it taken.
    pub fn take_nearest(&self, n: Vec3, taken: &mut [bool; MAX_WALL_CONTACTS]) -> Vec3 {
        let mut best: Option<(usize, f64)> = None;
        let used = self.count as usize;
        for (k, (normal, t)) in self.normal[..used].iter().zip(&taken[..used]).enumerate() {
            let d = normal.dot(n);
            if !t && d > 0.5 && best.is_none_or(|(_, b)| d > b) {
                best = Some((k, d));
            }
        }
        match best {
            Some((k, _)) => {
                taken[k] = true;
                self.spring[k]
            }
            None => Vec3::ZERO,
        }
    }
}

/// Candidate particle–wall entries in CSR rows by particle slot.
#[derive(Clone, Debug, Default)]
pub struct WallList {
    /// Row of particle `i` is `row_start[i]..row_start[i+1]`.
    pub row_start: Vec<u32>,
    /// Particle slot of each entry (the row it belongs to).
    pub particle: Vec<u32>,
    /// Wall body index of each entry.
    pub wall: Vec<u16>,
    /// Contact history of each entry.
    pub history: Vec<WallHistory>,
    /// Force on the particle of the step, N.
    pub force: Vec<Vec3>,
    /// Torque on the particle of the step, N·m.
    pub torque: Vec<Vec3>,
    /// Pure couple on the particle (rolling resistance); the wall gets its opposite.
    pub couple: Vec<Vec3>,
    /// Torque the entry's contacts exert on the body about its velocity origin, N·m.
    pub body_torque: Vec<Vec3>,
    /// Sum of normal force magnitudes of the step, N.
    pub normal_force: Vec<f64>,
    /// Sum of the elastic normal forces `kn δn` of the step, N.
    pub elastic_normal_force: Vec<f64>,
    /// Cohesive pull of the step, N (empty unless the cohesion plugin runs).
    pub cohesion: Vec<f64>,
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

    /// The mean contact normal of entry `k` (particle → wall; zero when not touching).
    #[inline]
    pub fn mean_normal(&self, k: usize) -> Vec3 {
        self.history[k].mean_normal()
    }

    /// Whether entry `k` touched at the last step.
    #[inline]
    pub fn touching(&self, k: usize) -> bool {
        self.history[k].count > 0
    }

    /// Lists, for every particle, the bodies whose surface is within
    /// `radius + reach + skin` of its centre.
    pub fn build(
        pos: &[Vec3],
        radius: &[f64],
        reach: &[f64],
        skin: f64,
        walls: &[PosedGeometry],
    ) -> WallList {
        let rows: Vec<Vec<u16>> = (0..pos.len())
            .into_par_iter()
            .with_min_len(256)
            .map_init(
                || (WallScratch::default(), Vec::<WallHit>::new()),
                |(scratch, hits), i| {
                    let mut row = Vec::new();
                    for (w, g) in walls.iter().enumerate() {
                        sphere_wall_hits(g, pos[i], radius[i], reach[i] + skin, scratch, hits);
                        if !hits.is_empty() {
                            row.push(w as u16);
                        }
                    }
                    row
                },
            )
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
            history: vec![WallHistory::default(); m],
            force: vec![Vec3::ZERO; m],
            torque: vec![Vec3::ZERO; m],
            couple: vec![Vec3::ZERO; m],
            body_torque: vec![Vec3::ZERO; m],
            normal_force: vec![0.0; m],
            elastic_normal_force: vec![0.0; m],
            cohesion: Vec::new(),
        }
    }

    /// Copies the history of persisting (particle, wall) entries from `old`.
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
                self.history[k] = old.history[q];
            }
        }
    }
}
