//! Owned copies of what an output frame needs, taken from the world in one pass so
//! the files can be written elsewhere (a writer thread) while the run goes on.

use bevy_ecs::prelude::*;
use glam::DVec3;

use super::tessellate::analytic_mesh;
use super::{MeshFrame, ParticleFrame};
use crate::components::{
    AngularVelocity, Group, MaterialId, Particle, Position, Radius, Slot, Velocity,
};
use crate::resources::{Domain, SimTime};
use crate::store::ParticleStore;
use crate::walls::kinematics::state_at;
use crate::walls::{KinematicMotion, Pose, WallBody, WallGeometry};

/// A wall body's surface in its own frame, taken once at the start of the outputs.
#[derive(Clone, Debug)]
pub struct BodyOutline {
    /// Body name from the scenario (file and series names derive from it).
    pub name: String,
    /// Index of the body in the wall store (the order of [`OwnedFrame::poses`]).
    pub index: u16,
    /// Whether the body moves (a fixed body's mesh is written once).
    pub moving: bool,
    /// Vertices in the body frame, m.
    pub vertices: Vec<DVec3>,
    /// Triangles as zero-based vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

impl BodyOutline {
    /// The vertices placed at `pose` (world coordinates, m).
    pub fn posed(&self, pose: &Pose) -> Vec<DVec3> {
        self.vertices
            .iter()
            .map(|&p| pose.transform_point(p))
            .collect()
    }
}

/// The outline of every wall body, in body-index order. Analytic primitives are
/// tessellated ([`analytic_mesh`]); an unbounded plane is drawn as a square of the
/// domain's half-diagonal.
pub fn body_outlines(world: &mut World) -> Vec<BodyOutline> {
    let extent = world
        .get_resource::<Domain>()
        .map_or(1.0, |d| 0.5 * (d.max - d.min).length());
    let mut q = world.query::<(&WallBody, Option<&KinematicMotion>)>();
    let mut out: Vec<BodyOutline> = q
        .iter(world)
        .map(|(body, motion)| {
            let (vertices, triangles) = match &body.geometry {
                WallGeometry::Analytic(a) => analytic_mesh(a, extent),
                WallGeometry::Mesh(m) => (
                    m.trimesh().vertices().to_vec(),
                    m.trimesh().indices().to_vec(),
                ),
            };
            BodyOutline {
                name: body.name.clone(),
                index: body.index,
                moving: motion.is_some(),
                vertices,
                triangles,
            }
        })
        .collect();
    out.sort_by_key(|b| b.index);
    out
}

/// One frame's particle arrays (sorted by particle id) and body poses, owned (SI units).
#[derive(Clone, Debug, Default)]
pub struct OwnedFrame {
    /// Simulated time, s.
    pub time: f64,
    /// Step number.
    pub step: u64,
    /// Stable particle ids, ascending.
    pub ids: Vec<u64>,
    /// Centres, m.
    pub positions: Vec<DVec3>,
    /// Radii, m.
    pub radii: Vec<f64>,
    /// Velocities, m/s.
    pub velocities: Vec<DVec3>,
    /// Spins, rad/s.
    pub angular_velocities: Vec<DVec3>,
    /// Sum of the normal-force magnitudes on each particle in the last step, N.
    pub normal_force: Vec<f64>,
    /// Material indices.
    pub material: Vec<u32>,
    /// Group / colour indices.
    pub group: Vec<u32>,
    /// Pose of each body, by body index.
    pub poses: Vec<Pose>,
}

impl OwnedFrame {
    /// A borrowed view for the writers.
    pub fn particles(&self) -> ParticleFrame<'_> {
        ParticleFrame {
            positions: &self.positions,
            radii: &self.radii,
            velocities: &self.velocities,
            angular_velocities: &self.angular_velocities,
            normal_force: &self.normal_force,
            material: &self.material,
            group: &self.group,
            ids: &self.ids,
        }
    }

    /// The bodies' meshes at this frame's poses, as (outline, world vertices).
    pub fn posed_bodies<'a>(
        &self,
        outlines: &'a [BodyOutline],
    ) -> Vec<(&'a BodyOutline, Vec<DVec3>)> {
        outlines
            .iter()
            .map(|b| {
                let pose = self
                    .poses
                    .get(b.index as usize)
                    .copied()
                    .unwrap_or_default();
                (b, b.posed(&pose))
            })
            .collect()
    }
}

/// Borrows posed bodies as [`MeshFrame`]s.
pub fn mesh_frames<'a>(posed: &'a [(&'a BodyOutline, Vec<DVec3>)]) -> Vec<MeshFrame<'a>> {
    posed
        .iter()
        .map(|(b, v)| MeshFrame {
            name: &b.name,
            vertices: v,
            triangles: &b.triangles,
        })
        .collect()
}

/// Copies the particles (sorted by id) and the body poses out of the world.
///
/// The normal force is the last step's, from the dense store (zero for a particle
/// not yet in it). Moving bodies are posed at the frame's time from their motion.
pub fn capture_frame(world: &mut World) -> OwnedFrame {
    let (t, step) = world
        .get_resource::<SimTime>()
        .map_or((0.0, 0), |s| (s.t, s.step));
    let mut q = world.query::<(
        &Particle,
        &Position,
        &Radius,
        &Velocity,
        &AngularVelocity,
        &MaterialId,
        &Group,
        Option<&Slot>,
    )>();
    let store = world.resource::<ParticleStore>();
    let mut rows: Vec<_> = q
        .iter(world)
        .map(|(p, x, r, v, w, m, g, slot)| {
            let fn_ = slot
                .and_then(|s| store.normal_force.get(s.0 as usize))
                .copied()
                .unwrap_or(0.0);
            (
                p.id,
                x.0,
                r.0,
                v.0,
                w.0,
                u32::from(m.0),
                u32::from(g.0),
                fn_,
            )
        })
        .collect();
    rows.sort_unstable_by_key(|r| r.0);
    let mut f = OwnedFrame {
        time: t,
        step,
        ..Default::default()
    };
    for (id, x, r, v, w, m, g, fn_) in rows {
        f.ids.push(id);
        f.positions.push(x);
        f.radii.push(r);
        f.velocities.push(v);
        f.angular_velocities.push(w);
        f.material.push(m);
        f.group.push(g);
        f.normal_force.push(fn_);
    }
    // a moving body at the frame's time: its stored pose is the one its last step's
    // forces were evaluated at (a step earlier under gfx)
    let mut bodies = world.query::<(&WallBody, &Pose, Option<&KinematicMotion>)>();
    let mut poses: Vec<(u16, Pose)> = bodies
        .iter(world)
        .map(|(b, p, k)| {
            let pose = k.map_or(*p, |k| state_at(&k.motion, &k.initial, t).pose);
            (b.index, pose)
        })
        .collect();
    poses.sort_by_key(|(i, _)| *i);
    let n = poses.last().map_or(0, |(i, _)| *i as usize + 1);
    f.poses = vec![Pose::IDENTITY; n];
    for (i, p) in poses {
        f.poses[i as usize] = p;
    }
    f
}
