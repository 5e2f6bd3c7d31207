//! Particles leaving the domain are removed and counted.

mod common;
use common::*;
use powdersim::scenario::DtSpec;
use powdersim::systems::resources::{Counters, Integrator};
use powdersim::systems::Vec3;

#[test]
fn leavers_are_removed_and_counted() {
    let m = material(2500.0, 1e5, 0.3, 0.5);
    let mut s = scenario(
        m.clone(),
        m,
        vec![
            particle(Vec3::new(0.0, 0.0, 0.0), Vec3::new(10.0, 0.0, 0.0), 1e-3),
            particle(Vec3::new(0.0, 0.5, 0.0), Vec3::ZERO, 1e-3),
        ],
        vec![],
        None,
        Integrator::Gfx,
        DtSpec::Fixed(1e-4),
    );
    s.domain.max = Vec3::splat(0.9);
    let mut sim = simulation(s);
    for _ in 0..2000 {
        sim.step();
    }
    assert_eq!(sim.particle_count(), 1);
    assert_eq!(sim.world().resource::<Counters>().particles_lost, 1);
    assert_eq!(states(&mut sim)[0].0, 1, "the resting particle stays");
}
