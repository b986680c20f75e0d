//! A spatial hash grid for fixed-radius queries over points (visible points or photons):
//! shared by every progressive method and later by VCM's vertex merging.
//!
//! (Implementation pending — see the API below.)

use glam::Vec3;

/// Points bucketed by the hash of their cell (cell edge set at build time). Rebuilding reuses
/// every allocation; queries allocate nothing.
#[derive(Clone, Debug, Default)]
pub struct HashGrid {}

impl HashGrid {
    pub fn new() -> HashGrid {
        HashGrid::default()
    }

    /// Rebuilds the grid over `positions` with cells of edge `cell_size` (> 0), reusing this
    /// grid's buffers. Parallel for large inputs; the result does not depend on the thread count.
    pub fn build(&mut self, positions: &[Vec3], cell_size: f32) {
        let _ = (positions, cell_size);
        unimplemented!()
    }

    /// Calls `f(index, d²)` once for every point with ‖p − query‖² < radius², whatever the
    /// radius relative to the cell size (every overlapped cell is visited exactly once, hash
    /// collisions included). `index` is the point's position in the slice given to `build`.
    pub fn for_each_within(&self, query: Vec3, radius: f32, f: impl FnMut(u32, f32)) {
        let _ = (query, radius, f);
        unimplemented!()
    }

    pub fn len(&self) -> usize {
        0
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Heap bytes held (capacity, not length).
    pub fn memory_bytes(&self) -> usize {
        0
    }
}
