//! Building a bevy `App` from a scenario: plugins for the enabled features, material,
//! wall and particle entities.

use crate::scenario::{self, LoadedScenario, ParticleSource, Scenario, ScenarioError};
use crate::scenario::{WallShape, WallSpec};
use bevy_app::App;
use powdersim_plugins::*;
use powdersim_systems::components::MaterialId;
use powdersim_systems::components::{particle_bundle, ParticleSpec};
use powdersim_systems::fill;
use powdersim_systems::material::{
    compile_pair_table, Material, MaterialProps, PairOverrides, PairTable,
};
use powdersim_systems::neighbour::NeighbourSettings;
use powdersim_systems::resources::{Domain, PhysicsSettings};
use powdersim_systems::restart;
use powdersim_systems::walls::{
    BodyLoad, BodyVelocity, KinematicMotion, Pose, WallBody, WallGeometry,
};
use std::sync::Arc;

/// An app built from a scenario, with what the driver needs to know about it.
pub struct BuiltApp {
    /// The bevy app (run its `Step` schedule).
    pub app: App,
    /// Time step, s.
    pub dt: f64,
    /// Shortest collision time, s (if known).
    pub t_col: Option<f64>,
    /// Whether the particles came from a restart file (forces already known).
    pub from_restart: bool,
    /// Particle count at the start.
    pub particles_initial: usize,
    /// Walls that enter after the fill: (scenario wall index, body index).
    pub pending_walls: Vec<(usize, u16)>,
}

pub use crate::restart_file::read_restart;

/// Material names and properties in index order.
pub fn material_list(s: &Scenario) -> Vec<(String, MaterialProps)> {
    s.materials
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

/// Builds the app for `loaded`.
pub fn build(loaded: &LoadedScenario) -> Result<BuiltApp, ScenarioError> {
    build_with(loaded, crate::testers::of(&loaded.scenario))
}

/// Builds the app for `loaded` with `tester` (the scenario's own, or one defined outside
/// the registry, see [`crate::run::run_with_tester`]).
pub fn build_with(
    loaded: &LoadedScenario,
    tester: Option<&dyn crate::testers::Tester>,
) -> Result<BuiltApp, ScenarioError> {
    build_from(loaded, tester, None)
}

/// [`build_with`], and for a fill that was cut off, its particles, contacts, walls and
/// clock from `fill_checkpoint` (the restart file of a checkpoint written during the
/// settle) instead of placed afresh: the walls that enter after the fill stay pending.
pub fn build_from(
    loaded: &LoadedScenario,
    tester: Option<&dyn crate::testers::Tester>,
    fill_checkpoint: Option<(&std::path::Path, &restart::RestartFile)>,
) -> Result<BuiltApp, ScenarioError> {
    let s = &loaded.scenario;
    let restart_file = match &s.particles {
        ParticleSource::Restart(p) => Some(read_restart(&loaded.resolve(p))?),
        _ => None,
    };
    let rmin = match (&s.particles, &restart_file) {
        (ParticleSource::Fill(f), _) => f.radius.min(),
        (ParticleSource::List(l), _) => l.iter().map(|p| p.radius).fold(f64::INFINITY, f64::min),
        (_, Some(r)) => r
            .particles
            .iter()
            .map(|p| p.r)
            .fold(f64::INFINITY, f64::min),
        _ => f64::INFINITY,
    };
    let rmin = if rmin.is_finite() { rmin } else { 1e-3 };
    let t_col = match &restart_file {
        Some(r) => {
            let mut kinds: Vec<(String, f64)> = Vec::new();
            for p in &r.particles {
                match kinds.iter_mut().find(|(m, _)| *m == p.material) {
                    Some(k) => k.1 = k.1.min(p.r),
                    None => kinds.push((p.material.clone(), p.r)),
                }
            }
            kinds.retain(|(m, _)| s.materials.contains_key(m));
            scenario::shortest_collision_time_for(s, &kinds)
        }
        None => scenario::shortest_collision_time(s),
    };
    let sizes = match &restart_file {
        Some(r) => crate::stability::size_ranges(
            r.particles
                .iter()
                .filter(|p| s.materials.contains_key(&p.material))
                .map(|p| (p.material.as_str(), p.r)),
        ),
        None => crate::stability::scenario_size_ranges(s).unwrap_or_default(),
    };
    let modes = crate::stability::active_modes(s, &sizes);
    let dt = scenario::time_step(s, t_col, &modes)?;

    let mut app = App::new();
    let physics = PhysicsSettings {
        integrator: s.physics.integrator,
        spin: s.physics.spin,
        clamp_normal_tension: s.physics.clamp_normal_tension,
        cohesion: false,
        contact: s.physics.contact,
    };
    app.add_plugins(CorePlugin {
        dt,
        neighbour: NeighbourSettings {
            // a restart continues with the skin of the run that wrote it
            skin: restart_file
                .as_ref()
                .and_then(|r| r.neighbour_skin)
                .unwrap_or(s.neighbour.skin_over_rmin * rmin),
            rule: s.neighbour.rebuild,
        },
        physics,
        domain: Domain {
            min: s.domain.min,
            max: s.domain.max,
        },
    });
    if let Some(g) = s.physics.gravity {
        app.add_plugins(GravityPlugin { g });
    }
    app.add_plugins(LsdContactPlugin);
    if s.physics.cohesion {
        app.add_plugins(CohesionPlugin);
    }
    if s.physics.rolling_resistance {
        app.add_plugins(RollingResistancePlugin {
            settings: powdersim_systems::resources::RollingSettings {
                model: s.physics.rolling_model,
                include_twist: s.physics.rolling_include_twist,
                normal_force: s.physics.rolling_normal_force,
                hertz: s.physics.contact == powdersim_systems::resources::ContactLaw::HertzMindlin,
            },
        });
    }
    app.add_plugins(IntegratorPlugin {
        integrator: s.physics.integrator,
    });
    if s.physics.spin {
        app.add_plugins(SpinPlugin);
    }
    app.add_plugins(DomainPlugin);
    if s.walls
        .iter()
        .any(|w| w.motion != crate::scenario::MotionSpec::Fixed)
    {
        app.add_plugins(KinematicsPlugin);
    }
    if let Some(t) = tester {
        t.build(&mut app, loaded)?;
    }
    app.add_plugins(LogPlugin {
        interval: s.output.log_interval,
    });

    // materials
    let mats = material_list(s);
    let index = |name: &str| mats.iter().position(|(n, _)| n == name).map(|i| i as u16);
    let mut overrides = Vec::new();
    for p in &s.pairs {
        if let (Some(a), Some(b)) = (index(&p.a), index(&p.b)) {
            overrides.push((a, b, p.values.clone()));
        }
    }
    let world = app.world_mut();
    for (i, (name, props)) in mats.iter().enumerate() {
        world.spawn(Material {
            name: name.clone(),
            index: i as u16,
            props: props.clone(),
        });
    }
    world.insert_resource(compile_pair_table(&mats, &overrides));
    world.insert_resource(PairOverrides(overrides));

    // walls: those that enter after the fill get the highest body indices
    let order = wall_order(s);
    let mut pending_walls = Vec::new();
    for (body, &i) in order.iter().enumerate() {
        if s.walls[i].after_fill && matches!(s.particles, ParticleSource::Fill(_)) {
            pending_walls.push((i, body as u16));
        } else {
            spawn_wall(world, loaded, i, body as u16, &physics, dt)?;
        }
    }
    world
        .run_system_cached(powdersim_systems::neighbour::system::refresh_wall_store)
        .map_err(|e| ScenarioError(format!("internal error preparing walls: {e}")))?;

    // particles
    let table = world.resource::<PairTable>().clone();
    let density = |m: u16| table.density[m as usize];
    let mut count = 0usize;
    match (&s.particles, restart_file) {
        (ParticleSource::List(list), _) => {
            for (i, p) in list.iter().enumerate() {
                let m = index(&p.material).unwrap_or(0);
                world.spawn(particle_bundle(&ParticleSpec {
                    id: i as u64,
                    position: p.position,
                    velocity: p.velocity,
                    angular_velocity: p.angular_velocity,
                    radius: p.radius,
                    density: density(m),
                    material: m,
                    group: p.group,
                }));
                count += 1;
            }
        }
        (ParticleSource::Fill(_), _) if fill_checkpoint.is_some() => {
            if let Some((path, file)) = fill_checkpoint {
                restart::restore(world, file, Some(dt))
                    .map_err(|e| ScenarioError(format!("{}: {e}", path.display())))?;
                count = file.particles.len();
            }
        }
        (ParticleSource::Fill(f), _) => {
            // Lattice sites that would touch a meshed tool already in place (a blade) are skipped.
            let tools: Vec<_> = world
                .resource::<powdersim_systems::walls::WallStore>()
                .geometry
                .iter()
                .filter(|g| matches!(g, powdersim_systems::walls::PosedGeometry::Mesh(..)))
                .cloned()
                .collect();
            let blocked = |c: powdersim_systems::Vec3, r: f64| {
                let mut scratch = powdersim_systems::walls::query::WallScratch::default();
                let mut hits = Vec::new();
                tools.iter().any(|g| {
                    powdersim_systems::walls::query::sphere_wall_hits(
                        g,
                        c,
                        r,
                        0.0,
                        &mut scratch,
                        &mut hits,
                    );
                    hits.iter().any(|h| h.overlap > 0.0)
                })
            };
            let placed = fill::place_avoiding(&f.region, f.count, &f.radius, s.seed, blocked)
                .map_err(|e| {
                    ScenarioError(format!("{}: particles.Fill: {e}", loaded.path.display()))
                })?;
            let m = index(&f.material).unwrap_or(0);
            for (i, (x, r)) in placed.into_iter().enumerate() {
                world.spawn(particle_bundle(&ParticleSpec {
                    id: i as u64,
                    position: x,
                    velocity: f.velocity,
                    angular_velocity: powdersim_systems::Vec3::ZERO,
                    radius: r,
                    density: density(m),
                    material: m,
                    group: f.group,
                }));
                count += 1;
            }
        }
        (ParticleSource::Restart(p), Some(file)) => {
            restart::restore(world, &file, Some(dt))
                .map_err(|e| ScenarioError(format!("{}: {e}", loaded.resolve(p).display())))?;
            count = file.particles.len();
            return Ok(BuiltApp {
                app,
                dt,
                t_col,
                from_restart: true,
                particles_initial: count,
                pending_walls,
            });
        }
        (ParticleSource::Restart(p), None) => {
            return Err(ScenarioError(format!(
                "{p}: the restart file could not be read"
            )));
        }
    }
    Ok(BuiltApp {
        app,
        dt,
        t_col,
        from_restart: false,
        particles_initial: count,
        pending_walls,
    })
}

/// Builds the geometry of wall `i`: analytic, read from a mesh file, or generated.
pub fn wall_geometry(
    loaded: &LoadedScenario,
    i: usize,
    w: &WallSpec,
) -> Result<WallGeometry, ScenarioError> {
    use crate::testers::ft4::geometry::{ft4_blade, ft4_vessel};
    use powdersim_systems::geometry::{read_mesh, ContactMesh};
    if let Some(a) = w.shape.analytic() {
        return Ok(WallGeometry::Analytic(a));
    }
    let field = format!("{}: walls[{i}] ({}).shape", loaded.path.display(), w.name);
    let mesh = match &w.shape {
        WallShape::Mesh { file, scale } => {
            let loaded_mesh = read_mesh(loaded.resolve(file), *scale)
                .map_err(|e| ScenarioError(format!("{field}: {e}")))?;
            for warning in &loaded_mesh.warnings {
                eprintln!("warning: {field}: {warning}");
            }
            loaded_mesh.mesh
        }
        WallShape::Ft4Vessel(p) => {
            ft4_vessel(p).map_err(|e| ScenarioError(format!("{field}: {e}")))?
        }
        WallShape::Ft4Blade(p) => {
            ft4_blade(p).map_err(|e| ScenarioError(format!("{field}: {e}")))?
        }
        WallShape::Ft4ShearHead(p) => crate::testers::ft4_shear_cell::geometry::ft4_shear_head(p)
            .map_err(|e| ScenarioError(format!("{field}: {e}")))?,
        // analytic shapes returned above
        WallShape::Plane { .. } | WallShape::CylinderInside { .. } => {
            return Err(ScenarioError(format!("{field}: not a mesh shape")))
        }
    };
    let contact = ContactMesh::new(&mesh).map_err(|e| ScenarioError(format!("{field}: {e}")))?;
    Ok(WallGeometry::Mesh(Arc::new(contact)))
}

/// Body indices: walls present from the start first, then those entering after the fill.
pub fn wall_order(s: &Scenario) -> Vec<usize> {
    let mut order: Vec<usize> = (0..s.walls.len())
        .filter(|&i| !s.walls[i].after_fill)
        .collect();
    order.extend((0..s.walls.len()).filter(|&i| s.walls[i].after_fill));
    order
}

/// Spawns scenario wall `i` as body `body`, posed at its motion's state at the first
/// force evaluation.
pub fn spawn_wall(
    world: &mut bevy_ecs::world::World,
    loaded: &LoadedScenario,
    i: usize,
    body: u16,
    physics: &PhysicsSettings,
    dt: f64,
) -> Result<(), ScenarioError> {
    let s = &loaded.scenario;
    let w = &s.walls[i];
    let material = s
        .materials
        .keys()
        .position(|k| *k == w.material)
        .unwrap_or(0) as u16;
    let geometry = wall_geometry(loaded, i, w)?;
    let initial = Pose {
        translation: w.pose.translation,
        rotation: powdersim_systems::Quat::from_axis_angle(
            w.pose.axis.normalize_or(powdersim_systems::Vec3::Z),
            w.pose.angle,
        ),
    };
    let t0 = powdersim_systems::walls::stage::force_time(
        &powdersim_systems::resources::SimTime {
            t: 0.0,
            dt,
            step: 0,
        },
        physics,
    );
    let motion = w.motion.to_motion();
    let state = powdersim_systems::walls::kinematics::state_at(&motion, &initial, t0);
    let velocity = BodyVelocity {
        linear: state.linear_velocity,
        angular: state.angular_velocity,
        origin: state.pose.translation,
    };
    let mut e = world.spawn((
        WallBody {
            name: w.name.clone(),
            index: body,
            geometry,
        },
        state.pose,
        velocity,
        MaterialId(material),
        BodyLoad::default(),
    ));
    match &motion {
        powdersim_systems::walls::kinematics::Motion::Fixed => {}
        powdersim_systems::walls::kinematics::Motion::ForceServo(servo) => {
            e.insert(powdersim_systems::walls::servo::ServoBody {
                servo: *servo,
                initial,
                state: powdersim_systems::walls::servo::ServoState::new(servo),
            });
        }
        motion => {
            e.insert(KinematicMotion {
                motion: motion.clone(),
                initial,
            });
        }
    }
    Ok(())
}
