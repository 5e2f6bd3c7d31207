//! The dense, cell-sorted working copy of particle state that the neighbour and contact
//! passes read (struct of arrays, indexed by slot), refreshed from the ECS every step.

use crate::Vec3;
use bevy_ecs::prelude::*;
use wide::f64x4;

/// Struct-of-arrays copy of every particle, in slot order.
#[derive(Resource, Default, Debug, Clone)]
pub struct ParticleStore {
    /// Entity of each slot.
    pub entity: Vec<Entity>,
    /// Stable particle id of each slot.
    pub id: Vec<u64>,
    /// Centre, m.
    pub pos: Vec<Vec3>,
    /// Velocity, m/s.
    pub vel: Vec<Vec3>,
    /// Spin, rad/s.
    pub omega: Vec<Vec3>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Inverse mass, 1/kg.
    pub inv_mass: Vec<f64>,
    /// Inverse moment of inertia.
    pub inv_inertia: Vec<f64>,
    /// Material index.
    pub material: Vec<u16>,
    /// Contact force of the step, N (gathered from the contact results).
    pub force: Vec<Vec3>,
    /// Contact torque of the step, N·m (without the rolling-resistance couples).
    pub torque: Vec<Vec3>,
    /// Rolling-resistance couple of the step, N·m (empty when the plugin is off). Kept
    /// apart from `torque` because Verlet applies it as a one-sided impulse.
    pub couple: Vec<Vec3>,
    /// Sum of normal-force magnitudes on the particle this step, N (for outputs).
    pub normal_force: Vec<f64>,
    /// Position at the last neighbour-list build, m.
    pub pos_at_build: Vec<Vec3>,
    /// Centre and radius of each slot as one vector `[x, y, z, R]`, m, kept equal to
    /// `pos` and `radius` (see [`ParticleStore::sync_spheres`]): the pair pass's contact
    /// test reads a candidate with one load.
    pub sphere: Vec<f64x4>,
}

impl ParticleStore {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// `[x, y, z, R]` of a centre and radius.
    #[inline]
    pub fn pack_sphere(x: Vec3, r: f64) -> f64x4 {
        f64x4::from_array([x.x, x.y, x.z, r])
    }

    /// Rewrites [`ParticleStore::sphere`] from `pos` and `radius` (after anything but
    /// the refresh pass changed positions).
    pub fn sync_spheres(&mut self) {
        self.sphere = self
            .pos
            .iter()
            .zip(&self.radius)
            .map(|(&x, &r)| Self::pack_sphere(x, r))
            .collect();
    }

    /// Largest radius (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }
}

/// A slice that parallel tasks write at disjoint indices.
///
/// Each task must write only the indices it owns (the contact pass gives each task a
/// contiguous range of rows, hence of pairs); that is the safety contract.
pub struct DisjointSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _life: std::marker::PhantomData<&'a mut [T]>,
}

unsafe impl<T: Send> Send for DisjointSlice<'_, T> {}
unsafe impl<T: Send> Sync for DisjointSlice<'_, T> {}

impl<'a, T> DisjointSlice<'a, T> {
    /// Wraps a mutable slice.
    pub fn new(s: &'a mut [T]) -> Self {
        DisjointSlice {
            ptr: s.as_mut_ptr(),
            len: s.len(),
            _life: std::marker::PhantomData,
        }
    }

    /// Writes `v` at `i`.
    ///
    /// # Safety
    /// No other task may read or write index `i` concurrently.
    #[inline]
    pub unsafe fn write(&self, i: usize, v: T) {
        assert!(i < self.len);
        unsafe { *self.ptr.add(i) = v };
    }

    /// Writes `v` at `i` without the bounds check.
    ///
    /// # Safety
    /// `i` must be below the wrapped slice's length, and no other task may read or write
    /// index `i` concurrently.
    #[inline(always)]
    pub unsafe fn write_unchecked(&self, i: usize, v: T) {
        debug_assert!(i < self.len);
        unsafe { *self.ptr.add(i) = v };
    }

    /// The pointer to index `i`, for reads spanning several indices.
    ///
    /// # Safety
    /// `i` must be at most the wrapped slice's length; what is read or written through
    /// the pointer falls under [`DisjointSlice::write_unchecked`]'s contract.
    #[inline(always)]
    pub unsafe fn ptr_at(&self, i: usize) -> *mut T {
        debug_assert!(i <= self.len);
        unsafe { self.ptr.add(i) }
    }

    /// Mutable access to index `i` without the bounds check.
    ///
    /// # Safety
    /// As [`DisjointSlice::write_unchecked`].
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn get_mut_unchecked(&self, i: usize) -> &mut T {
        debug_assert!(i < self.len);
        unsafe { &mut *self.ptr.add(i) }
    }

    /// Mutable access to index `i`.
    ///
    /// # Safety
    /// No other task may read or write index `i` concurrently.
    #[inline]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn get_mut(&self, i: usize) -> &mut T {
        assert!(i < self.len);
        unsafe { &mut *self.ptr.add(i) }
    }
}
