//! Sphere–triangle-mesh contact with feature priority and de-duplication (DESIGN.md §6).
//!
//! The closest point on each triangle and its feature (face, edge, vertex) come from our own
//! implementation of Ericson's "closest point on triangle" (Real-Time Collision Detection,
//! §5.1.5), which classifies the Voronoi region exactly and is allocation-free; parry is used
//! only for the BVH that collects candidate triangles (its own internal-edge handling is not
//! used). A face contact takes its normal from the triangle's plane and its distance from the
//! plane, so a tessellated flat floor gives exactly what an analytic plane gives.
//!
//! Per sphere (centre `c`, radius `r`, extra `reach`, all in the mesh's local frame):
//! 1. candidates: triangles whose AABB meets the cube `c ± (r + reach)` (BVH query);
//! 2. per triangle: closest point and feature; kept when its distance is `< r + reach`;
//! 3. deepest first (ties: face before edge before vertex, then triangle index), each candidate
//!    is accepted unless an accepted contact `k` supersedes it:
//!    - (a) it is an edge of a triangle around which `k` is a face contact, or `k` is that edge
//!      (DESIGN.md: drop an edge next to a face contact; both triangles report an edge);
//!    - (b) it is a vertex that `k` uses (a face of a triangle containing it, an edge ending at
//!      it, the same vertex) (DESIGN.md: drop a vertex used by a kept contact);
//!    - (c) its closest point is not in front of `k`'s tangent plane:
//!      `(p − p_k)·n_k <= coincidence_rel · r` (this covers closest points that coincide: a
//!      sphere exactly on a seam);
//!    - (d) its normal is within `merge_angle` of `k`'s (one smooth surface tessellated into
//!      facets).
//!
//!    Two faces with clearly different normals (a concave corner) both stay: each closest
//!    point is in front of the other's plane.
//!
//! Why the tangent-plane test: rules a and b alone are not enough on a finely tessellated flat
//! floor. A sphere over triangle A also reaches edges and vertices of triangles two or more
//! triangles away, whose neighbours have no face contact; those closest points lie in A's
//! plane and rule c drops them (the flat-floor tests fail without it). On a convex surface
//! every other closest point lies behind the deepest contact's tangent plane; in a concave
//! corner the other face's point lies in front of it. With the deepest-first order, rules a
//! and b are implied by rule c (breaking them fails no test); they are kept as the exact,
//! topological form of DESIGN.md's rules.
//!
//! Walls are two-sided: the normal points from the wall towards the sphere centre.
//! Known limit: on a faceted concave surface (the inside of a meshed cylinder) the merged
//! contact's normal switches from one facet's to the next at the seam: a jump of up to the
//! facet angle (3.75° for 96 segments). Use the analytic cylinder where that matters.

use std::collections::HashMap;

use glam::DVec3;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::shape::TriMesh;

use super::mesh::TriangleMesh;
use super::mesh_io::MeshError;

/// Which part of the mesh a contact's closest point lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    /// The interior of triangle `.0`.
    Face(u32),
    /// Edge `.1` (0: v0→v1, 1: v1→v2, 2: v2→v0) of triangle `.0`.
    Edge(u32, u8),
    /// The vertex with this index (the lowest index among vertices at that position).
    Vertex(u32),
}

/// One de-duplicated sphere–wall contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceContact {
    /// Closest point on the wall, m (mesh frame).
    pub point: DVec3,
    /// Unit normal from the wall towards the sphere centre.
    pub normal: DVec3,
    /// `r − distance`, m (negative for a contact within reach but not touching).
    pub overlap: f64,
    /// The feature the closest point lies on.
    pub feature: Feature,
}

/// Tolerances of the de-duplication.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactOptions {
    /// "On the tangent plane" / "coincident" tolerance, × radius (1e-9).
    pub coincidence_rel: f64,
    /// Contacts whose normals differ by less than this angle are one contact, rad (10°;
    /// 0 disables this merge).
    pub merge_angle: f64,
}

impl Default for ContactOptions {
    fn default() -> Self {
        Self {
            coincidence_rel: 1e-9,
            merge_angle: 10f64.to_radians(),
        }
    }
}

/// Feature of a triangle's closest point, local to the triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TriFeature {
    /// Inside the triangle.
    Face,
    /// On edge k (0: ab, 1: bc, 2: ca).
    Edge(u8),
    /// At corner k (0: a, 1: b, 2: c).
    Vertex(u8),
}

/// Closest point on triangle `abc` to `p` and its feature (Ericson, RTCD §5.1.5).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, TriFeature) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, TriFeature::Vertex(0));
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, TriFeature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (a + ab * (d1 / (d1 - d3)), TriFeature::Edge(0));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, TriFeature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (a + ac * (d2 / (d2 - d6)), TriFeature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, TriFeature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    (a + ab * (vb * denom) + ac * (vc * denom), TriFeature::Face)
}

/// A candidate contact before (and, once accepted, after) de-duplication.
#[derive(Clone, Copy, Debug)]
struct Raw {
    tri: u32,
    kind: TriFeature,
    /// Edge id (for edges) or canonical vertex id (for vertices).
    id: u32,
    point: DVec3,
    normal: DVec3,
    dist: f64,
}

/// Reusable buffers for [`ContactMesh::sphere_contacts`] (no allocation once warmed up).
#[derive(Clone, Debug, Default)]
pub struct ContactScratch {
    raw: Vec<Raw>,
    kept: Vec<Raw>,
}

/// A wall mesh prepared for sphere contacts: parry `TriMesh` (BVH) plus edge adjacency.
#[derive(Clone)]
pub struct ContactMesh {
    trimesh: TriMesh,
    normals: Vec<DVec3>,
    /// Canonical vertex id (lowest index at the same position) per vertex.
    canon: Vec<u32>,
    /// Edge id of each triangle edge.
    tri_edges: Vec<[u32; 3]>,
    /// Canonical end vertices of each edge.
    edge_verts: Vec<[u32; 2]>,
    /// CSR offsets into `edge_tris`, one more than the edge count.
    edge_start: Vec<u32>,
    /// Triangles around each edge.
    edge_tris: Vec<u32>,
    options: ContactOptions,
    removed: usize,
}

impl std::fmt::Debug for ContactMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactMesh")
            .field("triangles", &self.normals.len())
            .field("edges", &self.edge_verts.len())
            .field("options", &self.options)
            .finish()
    }
}

impl ContactMesh {
    /// Prepares `mesh` with the default [`ContactOptions`].
    pub fn new(mesh: &TriangleMesh) -> Result<Self, MeshError> {
        Self::with_options(mesh, ContactOptions::default())
    }

    /// Prepares `mesh`: validates it, drops degenerate triangles, builds the BVH and the
    /// edge→triangle adjacency (vertices at bit-identical positions count as one).
    pub fn with_options(mesh: &TriangleMesh, options: ContactOptions) -> Result<Self, MeshError> {
        let bad = |name, value: f64| MeshError::InvalidParameter {
            name,
            value,
            requirement: "must be finite and >= 0",
        };
        if !(options.coincidence_rel.is_finite() && options.coincidence_rel >= 0.0) {
            return Err(bad("coincidence_rel", options.coincidence_rel));
        }
        if !(options.merge_angle.is_finite() && options.merge_angle >= 0.0) {
            return Err(bad("merge_angle", options.merge_angle));
        }
        let mut cleaned = mesh.clone();
        let errors = cleaned.errors();
        if !errors.is_empty() {
            return Err(MeshError::invalid_mesh(&errors));
        }
        let removed = cleaned.clean();
        let trimesh = cleaned.to_trimesh()?;
        let normals = (0..cleaned.triangles.len())
            .map(|t| cleaned.triangle_normal(t).unwrap_or(DVec3::Z))
            .collect();
        let mut first_at: HashMap<[u64; 3], u32> = HashMap::new();
        let canon: Vec<u32> = cleaned
            .vertices
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let key = [
                    (v.x + 0.0).to_bits(),
                    (v.y + 0.0).to_bits(),
                    (v.z + 0.0).to_bits(),
                ];
                *first_at.entry(key).or_insert(i as u32)
            })
            .collect();
        let mut edge_ids: HashMap<[u32; 2], u32> = HashMap::new();
        let mut edge_verts = Vec::new();
        let mut tri_edges = Vec::with_capacity(cleaned.triangles.len());
        for tri in &cleaned.triangles {
            let mut ids = [0u32; 3];
            for (k, id) in ids.iter_mut().enumerate() {
                let (a, b) = (canon[tri[k] as usize], canon[tri[(k + 1) % 3] as usize]);
                let key = [a.min(b), a.max(b)];
                *id = *edge_ids.entry(key).or_insert_with(|| {
                    edge_verts.push(key);
                    (edge_verts.len() - 1) as u32
                });
            }
            tri_edges.push(ids);
        }
        let mut edge_start = vec![0u32; edge_verts.len() + 1];
        for ids in &tri_edges {
            for &e in ids {
                edge_start[e as usize + 1] += 1;
            }
        }
        for e in 0..edge_verts.len() {
            edge_start[e + 1] += edge_start[e];
        }
        let mut fill = edge_start.clone();
        let mut edge_tris = vec![0u32; edge_start[edge_verts.len()] as usize];
        for (t, ids) in tri_edges.iter().enumerate() {
            for &e in ids {
                edge_tris[fill[e as usize] as usize] = t as u32;
                fill[e as usize] += 1;
            }
        }
        Ok(Self {
            trimesh,
            normals,
            canon,
            tri_edges,
            edge_verts,
            edge_start,
            edge_tris,
            options,
            removed,
        })
    }

    /// The parry mesh (vertices, triangles and BVH) the contacts refer to.
    pub fn trimesh(&self) -> &TriMesh {
        &self.trimesh
    }

    /// Winding number of the mesh about `p`, body frame ([`super::mesh::winding_number`]):
    /// at least 1 inside a closed mesh, 0 outside.
    pub fn winding_number(&self, p: DVec3) -> f64 {
        let v = self.trimesh.vertices();
        let corners = self
            .trimesh
            .indices()
            .iter()
            .map(|t| t.map(|i| v[i as usize]));
        super::mesh::winding_number(corners, p)
    }

    /// Whether a sphere at `centre` (body frame) of radius `r` touches the mesh (within
    /// 5 % of r) or lies inside it: a particle a tool put there would overlap.
    pub fn takes_sphere(
        &self,
        centre: DVec3,
        r: f64,
        scratch: &mut ContactScratch,
        hits: &mut Vec<SurfaceContact>,
    ) -> bool {
        let bbox = self.trimesh.local_aabb();
        let reach = DVec3::splat(1.05 * r);
        let near = centre.cmpge(bbox.mins - reach).all() && centre.cmple(bbox.maxs + reach).all();
        if !near {
            return false;
        }
        let touches = self
            .sphere_contacts(centre, r, 0.05 * r, scratch, hits)
            .is_ok_and(|n| n > 0);
        touches || self.winding_number(centre) > 0.5
    }

    /// Number of triangles (after dropping degenerate ones).
    pub fn num_triangles(&self) -> usize {
        self.normals.len()
    }

    /// How many degenerate triangles were dropped when preparing the mesh.
    pub fn removed_degenerate(&self) -> usize {
        self.removed
    }

    /// The de-duplication tolerances in use.
    pub fn options(&self) -> ContactOptions {
        self.options
    }

    /// Unit normal (right-hand rule) of triangle `t`.
    pub fn triangle_normal(&self, t: u32) -> DVec3 {
        self.normals[t as usize]
    }

    /// Triangles sharing edge `edge` (0..3) of triangle `tri`, `tri` included.
    pub fn edge_triangles(&self, tri: u32, edge: u8) -> &[u32] {
        let e = self.tri_edges[tri as usize][edge as usize] as usize;
        &self.edge_tris[self.edge_start[e] as usize..self.edge_start[e + 1] as usize]
    }

    /// Convenience form of [`ContactMesh::sphere_contacts`] that allocates its result.
    pub fn contacts(
        &self,
        centre: DVec3,
        radius: f64,
        reach: f64,
    ) -> Result<Vec<SurfaceContact>, MeshError> {
        let mut out = Vec::new();
        self.sphere_contacts(
            centre,
            radius,
            reach,
            &mut ContactScratch::default(),
            &mut out,
        )?;
        Ok(out)
    }

    /// De-duplicated contacts of a sphere (mesh frame) into `out` (cleared first), keeping
    /// those whose distance is below `radius + reach`; returns how many.
    ///
    /// Errors on a non-finite centre, a radius that is not finite and positive, or a
    /// negative or non-finite reach.
    pub fn sphere_contacts(
        &self,
        centre: DVec3,
        radius: f64,
        reach: f64,
        scratch: &mut ContactScratch,
        out: &mut Vec<SurfaceContact>,
    ) -> Result<usize, MeshError> {
        out.clear();
        let requirement =
            "sphere centre must be finite, radius finite and > 0, reach finite and >= 0";
        for (name, value, ok) in [
            ("centre", centre.x + centre.y + centre.z, centre.is_finite()),
            ("radius", radius, radius.is_finite() && radius > 0.0),
            ("reach", reach, reach.is_finite() && reach >= 0.0),
        ] {
            if !ok {
                return Err(MeshError::InvalidParameter {
                    name,
                    value,
                    requirement,
                });
            }
        }
        let (raw, kept) = (&mut scratch.raw, &mut scratch.kept);
        self.collect(centre, radius + reach, raw);
        raw.sort_unstable_by(|a, b| {
            a.dist
                .total_cmp(&b.dist)
                .then(rank(a.kind).cmp(&rank(b.kind)))
                .then(a.tri.cmp(&b.tri))
        });
        let tol = self.options.coincidence_rel * radius;
        let cos_merge = self.options.merge_angle.cos();
        kept.clear();
        for c in raw.iter() {
            if !kept.iter().any(|k| self.supersedes(k, c, tol, cos_merge)) {
                kept.push(*c);
            }
        }
        out.extend(kept.iter().map(|c| SurfaceContact {
            point: c.point,
            normal: c.normal,
            overlap: radius - c.dist,
            feature: match c.kind {
                TriFeature::Face => Feature::Face(c.tri),
                TriFeature::Edge(k) => Feature::Edge(c.tri, k),
                TriFeature::Vertex(_) => Feature::Vertex(c.id),
            },
        }));
        Ok(out.len())
    }

    /// Closest point and feature of every triangle within `range` of `centre`.
    fn collect(&self, centre: DVec3, range: f64, raw: &mut Vec<Raw>) {
        raw.clear();
        let aabb = Aabb::new(centre - DVec3::splat(range), centre + DVec3::splat(range));
        let vertices = self.trimesh.vertices();
        let indices = self.trimesh.indices();
        for t in self.trimesh.bvh().intersect_aabb(&aabb) {
            let tri = indices[t as usize];
            let [a, b, c] = tri.map(|i| vertices[i as usize]);
            let n = self.normals[t as usize];
            let (point, kind) = closest_point_on_triangle(centre, a, b, c);
            let (point, normal, dist) = if kind == TriFeature::Face {
                let signed = (centre - a).dot(n);
                let normal = if signed >= 0.0 { n } else { -n };
                (centre - normal * signed.abs(), normal, signed.abs())
            } else {
                let d = centre - point;
                let dist = d.length();
                let normal = if dist > 0.0 { d / dist } else { n };
                (point, if normal.is_finite() { normal } else { n }, dist)
            };
            if dist >= range {
                continue;
            }
            let id = match kind {
                TriFeature::Face => 0,
                TriFeature::Edge(k) => self.tri_edges[t as usize][k as usize],
                TriFeature::Vertex(k) => self.canon[tri[k as usize] as usize],
            };
            raw.push(Raw {
                tri: t,
                kind,
                id,
                point,
                normal,
                dist,
            });
        }
    }

    /// Whether the kept contact `k` makes the (not deeper) candidate `c` redundant.
    fn supersedes(&self, k: &Raw, c: &Raw, tol: f64, cos_merge: f64) -> bool {
        let adjacent = match (c.kind, k.kind) {
            // Rule 4: an edge next to a face contact, or an edge already kept.
            (TriFeature::Edge(_), TriFeature::Face) => {
                self.edge_tris[self.edge_start[c.id as usize] as usize
                    ..self.edge_start[c.id as usize + 1] as usize]
                    .contains(&k.tri)
            }
            (TriFeature::Edge(_), TriFeature::Edge(_)) => k.id == c.id,
            // Rule 5: a vertex used by a kept contact.
            (TriFeature::Vertex(_), TriFeature::Face) => self.trimesh.indices()[k.tri as usize]
                .iter()
                .any(|&i| self.canon[i as usize] == c.id),
            (TriFeature::Vertex(_), TriFeature::Edge(_)) => {
                self.edge_verts[k.id as usize].contains(&c.id)
            }
            (TriFeature::Vertex(_), TriFeature::Vertex(_)) => k.id == c.id,
            _ => false,
        };
        // Rule 6: on or behind k's tangent plane (coincident points included), or nearly
        // parallel normals.
        adjacent || (c.point - k.point).dot(k.normal) <= tol || k.normal.dot(c.normal) > cos_merge
    }
}

/// Merge priority of a feature: faces first.
fn rank(kind: TriFeature) -> u8 {
    match kind {
        TriFeature::Face => 0,
        TriFeature::Edge(_) => 1,
        TriFeature::Vertex(_) => 2,
    }
}
