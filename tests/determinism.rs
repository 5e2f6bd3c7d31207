//! Reproducibility: a restarted run continues bit for bit, and 1 and 2 threads give the
//! same bits (the contact results are gathered in a fixed order, independent of the
//! thread count).

mod common;
use common::*;
use powdersim::scenario::DtSpec;
use powdersim::systems::resources::{Integrator, RollingModel};
use powdersim::systems::restart;
use powdersim::systems::Vec3;

/// 300 particles dropped into a cylinder (with walls, friction and spin).
fn bed(integrator: Integrator) -> powdersim::scenario::Scenario {
    let m = material(2500.0, 1e5, 0.3, 0.5);
    let mut ps = Vec::new();
    for i in 0..300u64 {
        let (a, b, c) = ((i % 7) as f64, ((i / 7) % 7) as f64, (i / 49) as f64);
        let r = 0.7e-3 + 0.2e-3 * ((i * 37 % 11) as f64 / 10.0);
        ps.push(particle(
            Vec3::new(
                -5.4e-3 + 1.8e-3 * a,
                -5.4e-3 + 1.8e-3 * b,
                1e-3 + 1.85e-3 * c,
            ),
            Vec3::new(0.0, 0.0, -0.1),
            r,
        ));
    }
    let mut s = scenario(
        m.clone(),
        m,
        ps,
        vec![plane(Vec3::ZERO, Vec3::Z)],
        Some(Vec3::new(0.0, 0.0, -9.81)),
        integrator,
        DtSpec::Fixed(2e-6),
    );
    s.walls.push(powdersim::scenario::WallSpec {
        name: "vessel".into(),
        material: "w".into(),
        shape: powdersim::scenario::WallShape::CylinderInside {
            base: Vec3::ZERO,
            axis: Vec3::Z,
            radius: 0.0125,
            height: 0.05,
        },
        pose: Default::default(),
        motion: Default::default(),
        after_fill: false,
    });
    s
}

fn run_steps(
    s: powdersim::scenario::Scenario,
    n: usize,
    threads: usize,
) -> Vec<(u64, Vec3, Vec3, Vec3)> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = simulation(s);
        for _ in 0..n {
            sim.step();
        }
        states(&mut sim)
    })
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    for integ in [Integrator::Gfx, Integrator::Verlet] {
        let a = run_steps(bed(integ), 3000, 1);
        let b = run_steps(bed(integ), 3000, 2);
        assert_eq!(a, b, "{integ:?}");
    }
}

/// [`bed`] with EPSD rolling resistance (its springs are contact history too).
fn epsd_bed(integrator: Integrator) -> powdersim::scenario::Scenario {
    let mut s = bed(integrator);
    for m in s.materials.values_mut() {
        m.mu_r = 0.2;
    }
    s.physics.rolling_resistance = true;
    s.physics.rolling_model = RollingModel::Epsd(Default::default());
    // spun particles, so that the rolling springs wind up in the first contacts
    if let powdersim::scenario::ParticleSource::List(ps) = &mut s.particles {
        for (i, p) in ps.iter_mut().enumerate() {
            let a = i as f64;
            p.angular_velocity = Vec3::new((1.3 * a).sin(), (0.7 * a).cos(), 0.2) * 50.0;
        }
    }
    s
}

#[test]
fn restart_continues_bit_identically() {
    let cases = [
        (Integrator::Gfx, bed as fn(Integrator) -> _),
        (Integrator::Verlet, bed),
        (Integrator::Gfx, epsd_bed),
        (Integrator::Verlet, epsd_bed),
    ];
    for (integ, bed) in cases {
        let n = 4000;
        let straight = run_steps(bed(integ), 2 * n, 2);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.json");
        {
            let mut sim = simulation(bed(integ));
            for _ in 0..n {
                sim.step();
            }
            sim.write_restart(&path).unwrap();
        }
        let file: restart::RestartFile =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        assert!(
            !file.pairs.is_empty() && !file.wall_contacts.is_empty(),
            "the test must carry contact history"
        );
        if bed(integ).physics.rolling_resistance {
            let wound = |v: &Vec3| v.length() > 0.0;
            assert!(
                file.pairs.iter().any(|p| wound(&p.rolling))
                    && file.wall_contacts.iter().any(|c| wound(&c.rolling)),
                "the EPSD case must carry rolling springs"
            );
        }
        let mut s = bed(integ);
        s.particles = powdersim::scenario::ParticleSource::Restart(path.display().to_string());
        let mut sim = powdersim::run::Simulation::new(powdersim::scenario::LoadedScenario {
            scenario: s,
            path: dir.path().join("s.ron"),
        })
        .unwrap();
        for _ in 0..n {
            sim.step();
        }
        assert_eq!(states(&mut sim), straight, "{integ:?}");
    }
}

/// Particle ids and slots in the order the ECS table iterates them.
fn table_order(sim: &mut powdersim::run::Simulation) -> Vec<(u64, u32)> {
    use powdersim::systems::components::{Particle, Slot};
    let w = sim.world();
    w.query::<(&Particle, &Slot)>()
        .iter(w)
        .map(|(p, s)| (p.id, s.0))
        .collect()
}

/// Steps of [`bed`] over which the particles land and pile up, so the lists are
/// rebuilt and the slots change.
const REORDERING_STEPS: usize = 20_000;

/// After list builds the ECS table holds the particles in store-slot order (so the
/// per-step passes over the ECS walk the store in order), though they were spawned in
/// another order.
#[test]
fn the_ecs_table_follows_the_store_after_a_build() {
    let mut sim = simulation(bed(Integrator::Verlet));
    for _ in 0..REORDERING_STEPS {
        sim.step();
    }
    let order = table_order(&mut sim);
    assert!(
        order.iter().enumerate().all(|(k, &(_, s))| s as usize == k),
        "table rows are not in slot order"
    );
    assert!(
        order.windows(2).any(|w| w[0].0 > w[1].0),
        "the spawn (id) order must differ from the cell order, or the test shows nothing"
    );
}

/// A component a plugin puts on particles is not among those the reordering moves:
/// then the table keeps its order, and each particle keeps its own component.
#[test]
fn particles_with_a_plugin_component_are_not_reordered() {
    #[derive(bevy_ecs::component::Component)]
    struct Tag(u64);
    let mut sim = simulation(bed(Integrator::Verlet));
    let before = table_order(&mut sim);
    {
        let w = sim.world();
        let tagged: Vec<(bevy_ecs::entity::Entity, u64)> = w
            .query::<(
                bevy_ecs::entity::Entity,
                &powdersim::systems::components::Particle,
            )>()
            .iter(w)
            .map(|(e, p)| (e, p.id))
            .collect();
        for (e, id) in tagged {
            w.entity_mut(e).insert(Tag(id));
        }
    }
    for _ in 0..REORDERING_STEPS {
        sim.step();
    }
    {
        let w = sim.world();
        let mut q = w.query::<(&powdersim::systems::components::Particle, &Tag)>();
        for (p, t) in q.iter(w) {
            assert_eq!(p.id, t.0, "a tag moved to another particle");
        }
    }
    let after = table_order(&mut sim);
    let ids = |o: &[(u64, u32)]| o.iter().map(|x| x.0).collect::<Vec<_>>();
    assert_eq!(ids(&after), ids(&before), "the tagged table was reordered");
    assert!(
        after.iter().enumerate().any(|(k, &(_, s))| s as usize != k),
        "the slots must have changed, or the test shows nothing"
    );
}
