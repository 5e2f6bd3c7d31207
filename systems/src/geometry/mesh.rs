//! An indexed triangle mesh in SI units (metres): validation, cleaning, simple
//! transforms and measures, and conversion into a parry3d-f64 [`TriMesh`].

use std::collections::HashMap;
use std::fmt;

use glam::DVec3;
use parry3d_f64::shape::TriMesh;

use super::mesh_io::MeshError;

/// Relative tolerance below which a triangle counts as degenerate:
/// `|e1 × e2| <= DEGENERATE_REL * (longest edge)²`.
pub const DEGENERATE_REL: f64 = 1e-12;

/// An indexed triangle mesh: vertex positions (metres) and triangles as vertex-index triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, metres.
    pub vertices: Vec<DVec3>,
    /// Triangles as counter-clockwise vertex-index triples (the normal follows the right-hand rule).
    pub triangles: Vec<[u32; 3]>,
}

/// How serious a [`MeshIssue`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The mesh is usable (after [`TriangleMesh::clean`]).
    Warning,
    /// The mesh cannot be used as it is.
    Error,
}

/// One problem found by [`TriangleMesh::validate`].
#[derive(Clone, Debug, PartialEq)]
pub enum MeshIssue {
    /// The mesh has no triangles (error).
    Empty,
    /// A vertex coordinate is NaN or infinite (error).
    NonFiniteVertex {
        /// Index of the vertex.
        vertex: usize,
    },
    /// A triangle refers to a vertex that does not exist (error).
    IndexOutOfRange {
        /// Index of the triangle.
        triangle: usize,
        /// The offending vertex index.
        index: u32,
    },
    /// A triangle has (numerically) zero area (warning; removed by [`TriangleMesh::clean`]).
    DegenerateTriangle {
        /// Index of the triangle.
        triangle: usize,
    },
}

impl MeshIssue {
    /// Whether this issue is a warning or an error.
    pub fn severity(&self) -> Severity {
        match self {
            MeshIssue::DegenerateTriangle { .. } => Severity::Warning,
            _ => Severity::Error,
        }
    }
}

impl fmt::Display for MeshIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshIssue::Empty => write!(f, "the mesh has no triangles"),
            MeshIssue::NonFiniteVertex { vertex } => {
                write!(f, "vertex {vertex} has a NaN or infinite coordinate")
            }
            MeshIssue::IndexOutOfRange { triangle, index } => write!(
                f,
                "triangle {triangle} refers to vertex {index}, which does not exist"
            ),
            MeshIssue::DegenerateTriangle { triangle } => {
                write!(f, "triangle {triangle} has zero area (degenerate)")
            }
        }
    }
}

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingBox {
    /// Minimum corner, metres.
    pub min: DVec3,
    /// Maximum corner, metres.
    pub max: DVec3,
}

impl BoundingBox {
    /// Edge lengths of the box, metres.
    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }
}

/// Winding number about `p` of the triangles `corners`: the sum of the solid angles they
/// subtend at `p` (Van Oosterom & Strackee 1983, signed by the winding) over 4π. For a
/// closed, outward-wound surface it is 1 at a point inside and 0 outside, whatever the
/// shape; a point on the surface gets about ½.
pub fn winding_number(corners: impl Iterator<Item = [DVec3; 3]>, p: DVec3) -> f64 {
    let total: f64 = corners
        .map(|[a, b, c]| {
            let (a, b, c) = (a - p, b - p, c - p);
            let (la, lb, lc) = (a.length(), b.length(), c.length());
            let num = a.dot(b.cross(c));
            let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
            2.0 * num.atan2(den)
        })
        .sum();
    total / (4.0 * std::f64::consts::PI)
}

/// Whether the triangle with these corners has (numerically) zero area.
pub fn is_degenerate(a: DVec3, b: DVec3, c: DVec3) -> bool {
    let longest = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    let cross = (b - a).cross(c - a).length();
    let has_area = cross.is_finite() && cross > DEGENERATE_REL * longest;
    !has_area
}

impl TriangleMesh {
    /// A mesh from vertices and triangles (not validated: call [`TriangleMesh::validate`]).
    pub fn new(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Self {
        Self {
            vertices,
            triangles,
        }
    }

    /// Corners of triangle `t` (panics if `t` or its indices are out of range: validate first).
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [i, j, k] = self.triangles[t];
        [
            self.vertices[i as usize],
            self.vertices[j as usize],
            self.vertices[k as usize],
        ]
    }

    /// Corners of triangle `t`, or `None` if an index is out of range.
    fn checked_corners(&self, t: usize) -> Option<[DVec3; 3]> {
        let tri = self.triangles.get(t)?;
        let v = |i: u32| self.vertices.get(i as usize).copied();
        Some([v(tri[0])?, v(tri[1])?, v(tri[2])?])
    }

    /// Every problem of the mesh: errors (NaN/inf, bad indices, empty) and warnings (degenerate).
    pub fn validate(&self) -> Vec<MeshIssue> {
        let mut issues = Vec::new();
        if self.triangles.is_empty() {
            issues.push(MeshIssue::Empty);
        }
        for (vertex, v) in self.vertices.iter().enumerate() {
            if !v.is_finite() {
                issues.push(MeshIssue::NonFiniteVertex { vertex });
            }
        }
        for (triangle, tri) in self.triangles.iter().enumerate() {
            let mut in_range = true;
            for &index in tri {
                if index as usize >= self.vertices.len() {
                    issues.push(MeshIssue::IndexOutOfRange { triangle, index });
                    in_range = false;
                }
            }
            if in_range {
                let [a, b, c] = self.corners(triangle);
                let repeated = tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0];
                if (a.is_finite() && b.is_finite() && c.is_finite())
                    && (repeated || is_degenerate(a, b, c))
                {
                    issues.push(MeshIssue::DegenerateTriangle { triangle });
                }
            }
        }
        issues
    }

    /// The error-severity issues of [`TriangleMesh::validate`] (empty when the mesh is usable).
    pub fn errors(&self) -> Vec<MeshIssue> {
        let mut issues = self.validate();
        issues.retain(|i| i.severity() == Severity::Error);
        issues
    }

    /// Removes degenerate triangles (zero area or repeated index); returns how many were removed.
    ///
    /// Triangles with out-of-range indices or non-finite corners are left alone (they are errors).
    pub fn clean(&mut self) -> usize {
        let before = self.triangles.len();
        let vertices = &self.vertices;
        self.triangles.retain(|tri| {
            let v = |i: u32| vertices.get(i as usize).copied();
            match (v(tri[0]), v(tri[1]), v(tri[2])) {
                (Some(a), Some(b), Some(c)) if a.is_finite() && b.is_finite() && c.is_finite() => {
                    let repeated = tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0];
                    !(repeated || is_degenerate(a, b, c))
                }
                _ => true,
            }
        });
        before - self.triangles.len()
    }

    /// Axis-aligned bounding box of the vertices used by triangles, or `None` for an empty mesh.
    pub fn bounding_box(&self) -> Option<BoundingBox> {
        let mut iter = self
            .triangles
            .iter()
            .flatten()
            .filter_map(|&i| self.vertices.get(i as usize));
        let first = *iter.next()?;
        let (min, max) = iter.fold((first, first), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        Some(BoundingBox { min, max })
    }

    /// Multiplies every coordinate by `factor` (per axis); a mirroring factor flips the winding.
    ///
    /// Errors when a factor is zero, NaN or infinite.
    pub fn scale(&mut self, factor: DVec3) -> Result<(), MeshError> {
        if !factor.is_finite() || factor.x == 0.0 || factor.y == 0.0 || factor.z == 0.0 {
            return Err(MeshError::InvalidScale {
                scale: format!("{factor}"),
            });
        }
        for v in &mut self.vertices {
            *v *= factor;
        }
        if factor.x * factor.y * factor.z < 0.0 {
            self.flip_winding();
        }
        Ok(())
    }

    /// Adds `offset` (metres) to every vertex.
    pub fn translate(&mut self, offset: DVec3) {
        for v in &mut self.vertices {
            *v += offset;
        }
    }

    /// Reverses the winding (and so the normal) of every triangle.
    pub fn flip_winding(&mut self) {
        for tri in &mut self.triangles {
            tri.swap(1, 2);
        }
    }

    /// Appends another mesh (its indices are offset past this mesh's vertices).
    pub fn append(&mut self, other: &TriangleMesh) {
        let offset = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + offset)));
    }

    /// Total area of the valid triangles, m².
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .filter_map(|t| self.checked_corners(t))
            .map(|[a, b, c]| 0.5 * (b - a).cross(c - a).length())
            .sum()
    }

    /// Signed enclosed volume, m³ (positive for a closed, outward-wound mesh).
    pub fn signed_volume(&self) -> f64 {
        (0..self.triangles.len())
            .filter_map(|t| self.checked_corners(t))
            .map(|[a, b, c]| a.dot(b.cross(c)) / 6.0)
            .sum()
    }

    /// Winding number of the mesh about `p` ([`winding_number`]): 1 inside a closed,
    /// outward-wound mesh, 0 outside, the number of parts containing `p` for a union of
    /// overlapping closed parts (the FT4 blade).
    pub fn winding_number(&self, p: DVec3) -> f64 {
        winding_number(
            (0..self.triangles.len()).filter_map(|t| self.checked_corners(t)),
            p,
        )
    }

    /// Unit normal of triangle `t` (right-hand rule), or `None` if it is invalid or degenerate.
    pub fn triangle_normal(&self, t: usize) -> Option<DVec3> {
        let [a, b, c] = self.checked_corners(t)?;
        let n = (b - a).cross(c - a);
        (!is_degenerate(a, b, c)).then(|| n.normalize())
    }

    /// Whether every undirected edge is used by exactly two triangles, once in each direction
    /// (closed, consistently wound). Vertices are compared by index.
    pub fn is_watertight(&self) -> bool {
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for tri in &self.triangles {
            for k in 0..3 {
                *directed.entry((tri[k], tri[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        !self.triangles.is_empty()
            && directed
                .iter()
                .all(|(&(a, b), &n)| n == 1 && directed.get(&(b, a)) == Some(&1))
    }

    /// Converts into a parry3d-f64 [`TriMesh`] (which builds its BVH).
    ///
    /// Errors when [`TriangleMesh::validate`] reports an error. Degenerate triangles are
    /// dropped from the copy handed to parry; call [`TriangleMesh::clean`] first if triangle
    /// indices must match.
    pub fn to_trimesh(&self) -> Result<TriMesh, MeshError> {
        let errors = self.errors();
        if !errors.is_empty() {
            return Err(MeshError::invalid_mesh(&errors));
        }
        let mut cleaned = self.clone();
        cleaned.clean();
        if cleaned.triangles.is_empty() {
            return Err(MeshError::invalid_mesh(&[MeshIssue::Empty]));
        }
        TriMesh::new(cleaned.vertices, cleaned.triangles).map_err(|e| MeshError::InvalidMesh {
            details: format!("parry3d refused the mesh: {e:?}"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> TriangleMesh {
        let v = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        let t = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        TriangleMesh::new(v, t)
    }

    #[test]
    fn winding_number_is_one_inside_zero_outside_half_on_a_face() {
        let m = unit_cube();
        assert!((m.winding_number(DVec3::splat(0.5)) - 1.0).abs() < 1e-12);
        assert!((m.winding_number(DVec3::new(0.9, 0.1, 0.2)) - 1.0).abs() < 1e-12);
        assert!(m.winding_number(DVec3::new(1.5, 0.5, 0.5)).abs() < 1e-12);
        assert!(m.winding_number(DVec3::new(-3.0, 7.0, 2.0)).abs() < 1e-12);
        assert!((m.winding_number(DVec3::new(0.5, 0.5, 1.0)) - 0.5).abs() < 1e-9);
        let mut inverted = m.clone();
        inverted.flip_winding();
        assert!((inverted.winding_number(DVec3::splat(0.5)) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn cube_measures() {
        let m = unit_cube();
        assert!(m.validate().is_empty());
        assert!(m.is_watertight());
        assert!((m.signed_volume() - 1.0).abs() < 1e-15);
        assert!((m.area() - 6.0).abs() < 1e-15);
        let bb = m.bounding_box().unwrap();
        assert_eq!(bb.min, DVec3::ZERO);
        assert_eq!(bb.max, DVec3::ONE);
    }

    #[test]
    fn scale_translate_and_mirror() {
        let mut m = unit_cube();
        m.scale(DVec3::new(0.001, 0.002, 0.003)).unwrap();
        m.translate(DVec3::new(1.0, 0.0, 0.0));
        assert!((m.signed_volume() - 6e-9).abs() < 1e-20);
        m.scale(DVec3::new(-1.0, 1.0, 1.0)).unwrap();
        assert!(m.signed_volume() > 0.0, "mirroring must flip the winding");
        assert!(m.scale(DVec3::new(0.0, 1.0, 1.0)).is_err());
        assert!(m.scale(DVec3::splat(f64::NAN)).is_err());
    }

    #[test]
    fn validation_finds_errors_and_warnings() {
        let mut m = unit_cube();
        m.vertices.push(DVec3::new(f64::NAN, 0.0, 0.0));
        m.triangles.push([0, 1, 99]);
        m.triangles.push([0, 0, 1]);
        m.triangles.push([0, 1, 1]);
        m.vertices.push(DVec3::new(2.0, 0.0, 0.0)); // collinear with 0 and 1
        m.triangles.push([0, 1, 9]);
        let issues = m.validate();
        assert!(issues.contains(&MeshIssue::NonFiniteVertex { vertex: 8 }));
        assert!(issues.contains(&MeshIssue::IndexOutOfRange {
            triangle: 12,
            index: 99
        }));
        let degenerate = issues
            .iter()
            .filter(|i| i.severity() == Severity::Warning)
            .count();
        assert_eq!(degenerate, 3);
        assert!(m.to_trimesh().is_err());
        assert_eq!(m.clean(), 3);
        assert_eq!(m.triangles.len(), 13);
        assert!(TriangleMesh::default().to_trimesh().is_err());
    }

    #[test]
    fn converts_to_parry_trimesh() {
        let mut m = unit_cube();
        m.vertices.push(DVec3::new(2.0, 0.0, 0.0));
        m.triangles.push([0, 1, 8]); // degenerate: dropped in the copy
        let tm = m.to_trimesh().unwrap();
        assert_eq!(tm.num_triangles(), 12);
        let aabb = tm.local_aabb();
        assert_eq!(aabb.mins, DVec3::ZERO);
    }
}
