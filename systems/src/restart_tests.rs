//! Tests of the restart file's checks: every problem names the field and the particle.

use crate::resources::{Counters, SimTime};
use crate::restart::*;
use crate::Vec3;

fn file() -> RestartFile {
    RestartFile {
        neighbour_skin: None,
        servo_states: Vec::new(),
        format: FORMAT.into(),
        version: VERSION,
        scenario: "t".into(),
        time: SimTime {
            t: 0.0,
            dt: 1e-6,
            step: 0,
        },
        counters: Counters::default(),
        steps_since_build: 0,
        particles: (0..3)
            .map(|i| ParticleRecord {
                id: 10 + i,
                x: Vec3::new(i as f64 * 3e-3, 0.0, 0.0),
                v: Vec3::ZERO,
                w: Vec3::ZERO,
                f: Vec3::ZERO,
                t: Vec3::ZERO,
                r: 1e-3,
                m: 1e-5,
                material: "p".into(),
                group: 0,
                x_build: Vec3::new(i as f64 * 3e-3, 0.0, 0.0),
            })
            .collect(),
        pairs: vec![PairRecord {
            a: 10,
            b: 11,
            spring: Vec3::ZERO,
            rolling: Vec3::ZERO,
        }],
        wall_contacts: vec![],
        wall_poses_at_build: vec![],
    }
}

#[test]
fn a_good_file_has_no_problem() {
    assert_eq!(file().problem(), None);
}

/// A message fragment and the change to a particle record that should produce it.
type Corruption = (&'static str, fn(&mut ParticleRecord));

#[test]
fn a_non_finite_value_names_the_particle_and_the_field() {
    let cases: [Corruption; 5] = [
        ("particles[1] (id 11).x =", |p| p.x.z = f64::NAN),
        ("particles[1] (id 11).v =", |p| p.v.y = f64::INFINITY),
        ("particles[1] (id 11).w =", |p| p.w.x = f64::NAN),
        ("particles[1] (id 11).x_build =", |p| p.x_build.x = f64::NAN),
        ("particles[1] (id 11).m = 0", |p| p.m = 0.0),
    ];
    for (want, spoil) in cases {
        let mut f = file();
        spoil(&mut f.particles[1]);
        let msg = f.problem().expect("a problem");
        assert!(msg.starts_with(want), "{want}: {msg}");
    }
}

#[test]
fn a_non_finite_spring_or_clock_is_named() {
    let mut f = file();
    f.pairs[0].spring.x = f64::NAN;
    let msg = f.problem().unwrap();
    assert!(
        msg.starts_with("pairs[0] (particles 10 and 11).spring"),
        "{msg}"
    );
    let mut f = file();
    f.time.dt = f64::NAN;
    assert!(f.problem().unwrap().starts_with("time: "));
}
