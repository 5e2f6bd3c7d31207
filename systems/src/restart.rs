//! Restart files: the complete state of a run (particles, forces, contact history, the
//! neighbour-list build state, counters), so that a restarted run continues bit for bit.

use crate::components::*;
use crate::material::PairTable;
use crate::neighbour::system::{rebuild, ContactLists, ParticleStateQuery};
use crate::neighbour::NeighbourSettings;
use crate::resources::{Counters, SimTime};
use crate::store::ParticleStore;
use crate::walls::WallStore;
use crate::Vec3;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemState;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Format tag written into every restart file.
pub const FORMAT: &str = "powdersim-restart";
/// Current format version.
pub const VERSION: u32 = 2;

/// One particle's full state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticleRecord {
    /// Stable id.
    pub id: u64,
    /// Centre, m.
    pub x: Vec3,
    /// Velocity, m/s.
    pub v: Vec3,
    /// Spin, rad/s.
    pub w: Vec3,
    /// Force of the last step, N (Verlet needs it).
    pub f: Vec3,
    /// Torque of the last step, N·m.
    pub t: Vec3,
    /// Radius, m.
    pub r: f64,
    /// Mass, kg.
    pub m: f64,
    /// Material name.
    pub material: String,
    /// Group / colour.
    pub group: u16,
    /// Centre at the last neighbour-list build, m.
    pub x_build: Vec3,
}

/// Tangential history of one particle–particle contact (spring on `a` from `b`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairRecord {
    /// Id of the first particle.
    pub a: u64,
    /// Id of the second particle.
    pub b: u64,
    /// Tangential spring, m.
    pub spring: Vec3,
    /// Rolling spring of the EPSD model (couple on `a`), N·m; zero otherwise (and in
    /// files written before it existed).
    #[serde(default)]
    pub rolling: Vec3,
}

/// Contact history of one particle with one wall body (up to four contacts).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallContactRecord {
    /// Particle id.
    pub particle: u64,
    /// Wall body index.
    pub wall: u16,
    /// Contact normals (particle → wall).
    pub normals: Vec<Vec3>,
    /// Tangential springs, m.
    pub springs: Vec<Vec3>,
    /// Rolling spring of the EPSD model (couple on the particle), N·m.
    #[serde(default)]
    pub rolling: Vec3,
}

/// The whole restart file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RestartFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// Format version.
    pub version: u32,
    /// Name of the scenario that wrote it.
    pub scenario: String,
    /// Clock.
    pub time: SimTime,
    /// Counters.
    pub counters: Counters,
    /// Steps since the last neighbour build.
    pub steps_since_build: u32,
    /// Particles in slot order.
    pub particles: Vec<ParticleRecord>,
    /// Touching particle pairs.
    pub pairs: Vec<PairRecord>,
    /// Touching wall contacts.
    pub wall_contacts: Vec<WallContactRecord>,
    /// Pose of each wall body at the last neighbour build (by body index).
    #[serde(default)]
    pub wall_poses_at_build: Vec<crate::walls::Pose>,
    /// The neighbour skin of the run that wrote it, m: a run from this file uses it, so
    /// that its lists (and so its sums) are those the writing run would have had.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neighbour_skin: Option<f64>,
    /// The state of each load-controlled body (by body index; see
    /// [`crate::walls::servo`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub servo_states: Vec<(u16, crate::walls::servo::ServoState)>,
}

impl RestartFile {
    /// Checks the file's contents; returns the first problem (with the particle id).
    pub fn problem(&self) -> Option<String> {
        if self.format != FORMAT {
            return Some(format!(
                "not a powdersim restart file (format tag {:?})",
                self.format
            ));
        }
        if self.version != VERSION {
            return Some(format!(
                "restart format version {} is not supported (this build reads {VERSION})",
                self.version
            ));
        }
        if !(self.time.t.is_finite() && self.time.dt.is_finite() && self.time.dt > 0.0) {
            return Some(format!(
                "time: t = {} s and dt = {} s must be finite (and dt > 0)",
                self.time.t, self.time.dt
            ));
        }
        for (i, p) in self.particles.iter().enumerate() {
            let vectors = [
                ("x", p.x),
                ("v", p.v),
                ("w", p.w),
                ("f", p.f),
                ("t", p.t),
                ("x_build", p.x_build),
            ];
            if let Some((field, v)) = vectors.iter().find(|(_, v)| !v.is_finite()) {
                return Some(format!(
                    "particles[{i}] (id {}).{field} = {v} is not finite: the state was written after a NaN or an \
                     overflow (restart from restart.before_failure.json, or an earlier file)",
                    p.id
                ));
            }
            for (field, v) in [("r", p.r), ("m", p.m)] {
                if !(v > 0.0 && v.is_finite()) {
                    return Some(format!(
                        "particles[{i}] (id {}).{field} = {v} must be finite and > 0 (radius in m, mass in kg)",
                        p.id
                    ));
                }
            }
        }
        for (i, c) in self.pairs.iter().enumerate() {
            if !c.spring.is_finite() {
                return Some(format!(
                    "pairs[{i}] (particles {} and {}).spring = {} is not finite",
                    c.a, c.b, c.spring
                ));
            }
            if !c.rolling.is_finite() {
                return Some(format!(
                    "pairs[{i}] (particles {} and {}).rolling = {} is not finite",
                    c.a, c.b, c.rolling
                ));
            }
        }
        for (i, c) in self.wall_contacts.iter().enumerate() {
            if !(c.normals.iter().chain(&c.springs).all(|v| v.is_finite()) && c.rolling.is_finite())
            {
                return Some(format!(
                    "wall_contacts[{i}] (particle {}, wall {}): a normal, spring or rolling spring is not finite",
                    c.particle, c.wall
                ));
            }
        }
        for (i, pose) in self.wall_poses_at_build.iter().enumerate() {
            if !(pose.translation.is_finite() && pose.rotation.is_finite()) {
                return Some(format!("wall_poses_at_build[{i}] is not finite"));
            }
        }
        None
    }
}

/// Captures the world's state into a restart record.
pub fn capture(world: &mut World, scenario: &str) -> RestartFile {
    let servo_states = crate::walls::servo::capture_servo_states(world);
    let table = world.resource::<PairTable>().clone();
    let store = world.resource::<ParticleStore>().clone();
    let lists = world.resource::<ContactLists>().clone();
    let mut q = world.query::<(
        &Particle,
        &Slot,
        &Position,
        &Velocity,
        &AngularVelocity,
        &Force,
        &Torque,
        &Radius,
        &Mass,
        &MaterialId,
        &Group,
    )>();
    let mut particles: Vec<(u32, ParticleRecord)> = q
        .iter(world)
        .map(|(p, s, x, v, w, f, t, r, m, mat, g)| {
            let x_build = store.pos_at_build.get(s.0 as usize).copied().unwrap_or(x.0);
            (
                s.0,
                ParticleRecord {
                    id: p.id,
                    x: x.0,
                    v: v.0,
                    w: w.0,
                    f: f.0,
                    t: t.0,
                    r: r.0,
                    m: m.mass,
                    material: table.names.get(mat.0 as usize).cloned().unwrap_or_default(),
                    group: g.0,
                    x_build,
                },
            )
        })
        .collect();
    particles.sort_by_key(|(s, p)| (*s, p.id));
    let mut pairs = Vec::new();
    for i in 0..lists.pairs.rows().min(store.len()) {
        for k in lists.pairs.row(i) {
            if lists.pairs.touching[k] {
                let j = lists.pairs.partner[k] as usize;
                pairs.push(PairRecord {
                    a: store.id[i],
                    b: store.id[j],
                    spring: lists.pairs.spring[k],
                    rolling: lists
                        .pairs
                        .rolling_spring
                        .get(k)
                        .copied()
                        .unwrap_or_default(),
                });
            }
        }
    }
    let wall_contacts = (0..lists.walls.len())
        .filter(|&k| lists.walls.touching(k))
        .map(|k| {
            let h = &lists.walls.history[k];
            WallContactRecord {
                particle: store.id[lists.walls.particle[k] as usize],
                wall: lists.walls.wall[k],
                normals: h.normal[..h.count as usize].to_vec(),
                springs: h.spring[..h.count as usize].to_vec(),
                rolling: h.rolling,
            }
        })
        .collect();
    RestartFile {
        format: FORMAT.into(),
        version: VERSION,
        scenario: scenario.into(),
        time: *world.resource::<SimTime>(),
        counters: *world.resource::<Counters>(),
        steps_since_build: lists.steps_since_build,
        particles: particles.into_iter().map(|(_, p)| p).collect(),
        pairs,
        wall_contacts,
        wall_poses_at_build: world.resource::<WallStore>().pose_at_build.clone(),
        neighbour_skin: Some(world.resource::<NeighbourSettings>().skin),
        servo_states,
    }
}

/// Spawns the restart's particles into `world` and restores the lists and history.
///
/// Materials must already be compiled into the [`PairTable`] (names are matched). The
/// time step of the scenario is kept if `keep_dt` is given.
pub fn restore(world: &mut World, file: &RestartFile, keep_dt: Option<f64>) -> Result<(), String> {
    if let Some(p) = file.problem() {
        return Err(p);
    }
    let table = world.resource::<PairTable>().clone();
    for p in &file.particles {
        let mat = table.index_of(&p.material).ok_or_else(|| {
            format!(
                "particle {} uses material {:?}, which the scenario does not define (it has {:?})",
                p.id, p.material, table.names
            )
        })?;
        let mass = Mass {
            mass: p.m,
            inv_mass: 1.0 / p.m,
            inv_inertia: 1.0 / (0.4 * p.m * p.r * p.r),
        };
        // Positions at the last build first, so the rebuild below reproduces that list.
        world.spawn((
            Particle { id: p.id },
            Radius(p.r),
            mass,
            Position(p.x_build),
            Velocity(p.v),
            AngularVelocity(p.w),
            Force(p.f),
            Torque(p.t),
            PreviousForce::default(),
            MaterialId(mat),
            Group(p.group),
            Slot(u32::MAX),
        ));
    }
    let mut time = file.time;
    if let Some(dt) = keep_dt {
        time.dt = dt;
    }
    world.insert_resource(time);
    world.insert_resource(file.counters);
    let settings = *world.resource::<NeighbourSettings>();
    let physics = *world.resource::<crate::resources::PhysicsSettings>();
    // The lists are rebuilt with the walls where they stood at the last build.
    let mut walls = world.resource::<WallStore>().clone();
    if file.wall_poses_at_build.len() == walls.len() {
        let mut q = world.query::<&crate::walls::WallBody>();
        for body in q.iter(world) {
            let i = body.index as usize;
            walls.geometry[i] =
                crate::walls::PosedGeometry::new(&body.geometry, &file.wall_poses_at_build[i]);
        }
        walls.pose_at_build = file.wall_poses_at_build.clone();
        // the store's geometry must be posed where pose_at_build says: the refresh
        // re-poses an analytic wall only when its pose differs from pose_at_build, so a
        // wall spawned at its t = 0 pose (a gate that has since dropped away) would
        // otherwise stay there for the contacts and the next rebuild
        let mut store = world.resource_mut::<WallStore>();
        store.pose_at_build = file.wall_poses_at_build.clone();
        store.geometry = walls.geometry.clone();
    }
    let mut store = std::mem::take(&mut *world.resource_mut::<ParticleStore>());
    let mut lists = std::mem::take(&mut *world.resource_mut::<ContactLists>());
    let mut state: SystemState<ParticleStateQuery> = SystemState::new(world);
    {
        let Ok(mut q) = state.get_mut(world) else {
            return Err("internal error: the particle query could not be built".into());
        };
        rebuild(
            &mut q, &settings, &physics, &table, &walls, &mut store, &mut lists,
        );
    }
    // history
    let pair_map: HashMap<(u64, u64), (Vec3, Vec3)> = file
        .pairs
        .iter()
        .map(|r| ((r.a, r.b), (r.spring, r.rolling)))
        .collect();
    if file.pairs.iter().any(|r| r.rolling != Vec3::ZERO) {
        lists.pairs.rolling_spring = vec![Vec3::ZERO; lists.pairs.len()];
    }
    for i in 0..lists.pairs.rows() {
        for k in lists.pairs.row(i) {
            let (a, b) = (store.id[i], store.id[lists.pairs.partner[k] as usize]);
            let s = pair_map
                .get(&(a, b))
                .copied()
                .or_else(|| pair_map.get(&(b, a)).map(|(s, m)| (-*s, -*m)));
            if let Some((s, m)) = s {
                lists.pairs.spring[k] = s;
                lists.pairs.touching[k] = true;
                if let Some(slot) = lists.pairs.rolling_spring.get_mut(k) {
                    *slot = m;
                }
            }
        }
    }
    let wall_map: HashMap<(u64, u16), &WallContactRecord> = file
        .wall_contacts
        .iter()
        .map(|r| ((r.particle, r.wall), r))
        .collect();
    for k in 0..lists.walls.len() {
        let key = (
            store.id[lists.walls.particle[k] as usize],
            lists.walls.wall[k],
        );
        if let Some(r) = wall_map.get(&key) {
            let h = &mut lists.walls.history[k];
            let n = r.normals.len().min(r.springs.len()).min(h.normal.len());
            h.count = n as u8;
            h.normal[..n].copy_from_slice(&r.normals[..n]);
            h.spring[..n].copy_from_slice(&r.springs[..n]);
            h.rolling = if n > 0 { r.rolling } else { Vec3::ZERO };
        }
    }
    lists.steps_since_build = file.steps_since_build;
    // real positions
    let by_id: HashMap<u64, Vec3> = file.particles.iter().map(|p| (p.id, p.x)).collect();
    let mut q = world.query::<(&Particle, &Slot, &mut Position)>();
    for (p, s, mut x) in q.iter_mut(world) {
        x.0 = by_id[&p.id];
        store.pos[s.0 as usize] = x.0;
    }
    store.sync_spheres();
    world.insert_resource(store);
    world.insert_resource(lists);
    crate::walls::servo::restore_servo_states(world, &file.servo_states);
    Ok(())
}
