//! Particles wedged between the FT4 blade and another wall (the vessel, the floor): at
//! each FT4 sample, the particles that touch the blade and another body at once, and
//! the largest such count over the run. The blade tip clears the 25 mm vessel by 0.75
//! mm, less than a particle diameter, so a particle caught there is squeezed between two
//! rigid bodies; this says whether it happened and when.

use super::sampler::Ft4Sampler;
use bevy_ecs::prelude::*;
use powdersim_systems::neighbour::system::ContactLists;
use powdersim_systems::neighbour::walls::WallList;

/// The largest number of particles touching the blade and another body at one sample.
#[derive(
    Resource, Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize,
)]
pub struct BladeWedging {
    /// Samples of the sampler already looked at.
    pub seen: usize,
    /// Largest count at one sample.
    pub max_wedged: u32,
    /// Time of the sample with the largest count, s.
    pub time_of_max: f64,
}

/// Particles whose wall entries touch body `blade` and at least one other body.
pub fn wedged_particles(list: &WallList, blade: u16) -> u32 {
    let rows = list.row_start.len().saturating_sub(1);
    (0..rows)
        .filter(|&i| {
            let (mut on_blade, mut on_other) = (false, false);
            for k in list.row(i).filter(|&k| list.touching(k)) {
                if list.wall[k] == blade {
                    on_blade = true;
                } else {
                    on_other = true;
                }
            }
            on_blade && on_other
        })
        .count() as u32
}

/// Counts the wedged particles at each new FT4 sample and keeps the largest count.
pub fn record_blade_wedging(
    sampler: Res<Ft4Sampler>,
    lists: Res<ContactLists>,
    mut wedging: ResMut<BladeWedging>,
) {
    let n = sampler.samples.len();
    if n == wedging.seen {
        return;
    }
    wedging.seen = n;
    let count = wedged_particles(&lists.walls, sampler.blade);
    if count > wedging.max_wedged {
        wedging.max_wedged = count;
        wedging.time_of_max = sampler.samples[n - 1].time;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use powdersim_systems::neighbour::walls::WallHistory;
    use powdersim_systems::Vec3;

    #[test]
    fn only_particles_on_the_blade_and_another_body_count() {
        // particle 0: blade (2) and vessel (1); particle 1: blade only; particle 2:
        // vessel and floor; particle 3: blade entry listed but not touching, and vessel
        let touching = WallHistory {
            count: 1,
            ..Default::default()
        };
        let apart = WallHistory::default();
        let entries = [
            (0, 2, touching),
            (0, 1, touching),
            (1, 2, touching),
            (2, 0, touching),
            (2, 1, touching),
            (3, 2, apart),
            (3, 1, touching),
        ];
        let mut list = WallList {
            row_start: vec![0, 2, 3, 5, 7],
            ..Default::default()
        };
        for (i, w, h) in entries {
            list.particle.push(i);
            list.wall.push(w);
            list.history.push(h);
            list.force.push(Vec3::ZERO);
        }
        assert_eq!(wedged_particles(&list, 2), 1);
        assert_eq!(wedged_particles(&list, 1), 2);
        assert_eq!(wedged_particles(&WallList::default(), 2), 0);
    }
}
