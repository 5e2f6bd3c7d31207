//! Plain-data views of one output frame: particles as parallel slices, wall meshes as triangles.

use glam::DVec3;

use super::OutputError;

/// One frame of particle data as parallel slices, all of the same length (SI units).
#[derive(Debug, Clone, Copy)]
pub struct ParticleFrame<'a> {
    /// Centre positions (m).
    pub positions: &'a [DVec3],
    /// Radii (m).
    pub radii: &'a [f64],
    /// Translational velocities (m/s).
    pub velocities: &'a [DVec3],
    /// Angular velocities, the spin (rad/s).
    pub angular_velocities: &'a [DVec3],
    /// Magnitude of the total normal contact force on each particle (N).
    pub normal_force: &'a [f64],
    /// Material index of each particle.
    pub material: &'a [u32],
    /// Group / colour index of each particle (e.g. layer colouring).
    pub group: &'a [u32],
    /// Stable particle identifiers.
    pub ids: &'a [u64],
}

impl ParticleFrame<'_> {
    /// Checks that all slices have the same length and all reals are finite; returns that length.
    pub fn validate(&self, what: &str) -> Result<usize, OutputError> {
        let n = self.positions.len();
        let lengths = [
            ("radii", self.radii.len()),
            ("velocities", self.velocities.len()),
            ("angular_velocities", self.angular_velocities.len()),
            ("normal_force", self.normal_force.len()),
            ("material", self.material.len()),
            ("group", self.group.len()),
            ("ids", self.ids.len()),
        ];
        for (name, len) in lengths {
            if len != n {
                return Err(OutputError::invalid(
                    what,
                    format!("{name} has {len} entries but positions has {n}: every slice of a ParticleFrame must have one entry per particle"),
                ));
            }
        }
        check_finite_vec3(what, "positions", self.positions)?;
        check_finite_vec3(what, "velocities", self.velocities)?;
        check_finite_vec3(what, "angular_velocities", self.angular_velocities)?;
        check_finite(what, "radii", self.radii)?;
        check_finite(what, "normal_force", self.normal_force)?;
        Ok(n)
    }
}

/// A triangle mesh already posed in world coordinates (m), with a display name.
#[derive(Debug, Clone, Copy)]
pub struct MeshFrame<'a> {
    /// Name shown by the viewer (EnSight part description); one line, at most 79 characters.
    pub name: &'a str,
    /// Vertex positions in world coordinates (m).
    pub vertices: &'a [DVec3],
    /// Triangles as zero-based indices into `vertices`.
    pub triangles: &'a [[u32; 3]],
}

impl MeshFrame<'_> {
    /// Checks that vertices are finite and every triangle index is in range.
    pub fn validate(&self, what: &str) -> Result<(), OutputError> {
        check_finite_vec3(what, "mesh vertices", self.vertices)?;
        let n = self.vertices.len();
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(&bad) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(OutputError::invalid(
                    what,
                    format!(
                        "mesh '{}': triangle {t} refers to vertex {bad} but there are only {n} vertices",
                        self.name
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Errors on the first non-finite value of `values`, naming the array and index.
pub(crate) fn check_finite(what: &str, array: &str, values: &[f64]) -> Result<(), OutputError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(OutputError::invalid(
            what,
            format!(
                "{array}[{i}] is {} (not finite): the simulation state is broken at that entry",
                values[i]
            ),
        )),
    }
}

/// Errors on the first vector of `values` with a non-finite component.
pub(crate) fn check_finite_vec3(
    what: &str,
    array: &str,
    values: &[DVec3],
) -> Result<(), OutputError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(OutputError::invalid(
            what,
            format!(
                "{array}[{i}] is {} (not finite): the simulation state is broken at that entry",
                values[i]
            ),
        )),
    }
}
