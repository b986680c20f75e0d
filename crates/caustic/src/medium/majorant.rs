//! The majorant grid of a heterogeneous medium: a coarse grid (at most 16³ cells) over the
//! unit cube of the density volume holding, per cell, the largest extinction any lookup in
//! the cell can return (conservative for trilinear filtering: the maximum over every voxel
//! a tap reaches, wrap mode included, [`super::volume::Volume::max_over_box`]). A ray is cut
//! into segments of constant majorant by a 3D DDA (Amanatides & Woo 1987), as pbrt-v4's
//! `DDAMajorantIterator` (`media.h`) does; delta and ratio tracking then sample
//! exponential steps against each segment's majorant.

use super::volume::Volume;
use glam::Vec3;

/// Cells per axis (at most; never more than the voxels along that axis).
pub const MAJORANT_CELLS: u32 = 16;

#[derive(Clone, Debug)]
pub struct MajorantGrid {
    res: [i32; 3],
    /// Per cell, x fastest: the majorant (already multiplied by the medium's `scale`).
    max: Box<[f32]>,
}

impl MajorantGrid {
    /// The grid over `volume` (its local unit cube), values scaled by `scale`.
    pub fn new(volume: &Volume, scale: f32) -> MajorantGrid {
        let vres = match &volume.data {
            super::volume::VolumeData::Const(_) => [1, 1, 1],
            super::volume::VolumeData::Grid(g) => g.resolution(),
        };
        let res = vres.map(|r| r.clamp(1, MAJORANT_CELLS) as i32);
        let mut max = Vec::with_capacity((res[0] * res[1] * res[2]) as usize);
        let inv = Vec3::new(1.0 / res[0] as f32, 1.0 / res[1] as f32, 1.0 / res[2] as f32);
        for z in 0..res[2] {
            for y in 0..res[1] {
                for x in 0..res[0] {
                    let lo = Vec3::new(x as f32, y as f32, z as f32) * inv;
                    let hi = Vec3::new((x + 1) as f32, (y + 1) as f32, (z + 1) as f32) * inv;
                    max.push(scale * volume.max_over_box(lo, hi).max(0.0));
                }
            }
        }
        MajorantGrid { res, max: max.into_boxed_slice() }
    }

    /// A grid with given cell values (tests).
    pub fn from_cells(res: [u32; 3], cells: Vec<f32>) -> MajorantGrid {
        assert_eq!(cells.len(), (res[0] * res[1] * res[2]) as usize);
        MajorantGrid { res: res.map(|r| r as i32), max: cells.into_boxed_slice() }
    }

    pub fn resolution(&self) -> [u32; 3] {
        self.res.map(|r| r as u32)
    }

    /// The majorant of the cell holding the local point `p` (clamped into the grid).
    pub fn at(&self, p: Vec3) -> f32 {
        let c = |k: usize| ((p[k] * self.res[k] as f32).floor() as i32).clamp(0, self.res[k] - 1);
        self.cell(c(0), c(1), c(2))
    }

    #[inline]
    fn cell(&self, x: i32, y: i32, z: i32) -> f32 {
        self.max[((z * self.res[1] + y) * self.res[0] + x) as usize]
    }

    /// Largest cell value.
    pub fn max(&self) -> f32 {
        self.max.iter().cloned().fold(0.0, f32::max)
    }

    /// Scales every cell (tests: a majorant deliberately set below the density).
    pub fn scaled(mut self, f: f32) -> MajorantGrid {
        self.max.iter_mut().for_each(|m| *m *= f);
        self
    }

    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(&*self.max)
    }

    /// The segments of constant majorant along the local ray `o + t·d` for `t ∈ [t0, t1]`
    /// (already clipped to the unit cube).
    #[inline]
    pub fn segments(&self, o: Vec3, d: Vec3, t0: f32, t1: f32) -> Dda<'_> {
        Dda::new(self, o, d, t0, t1)
    }
}

/// A constant-majorant segment `[t0, t1)` of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub t0: f32,
    pub t1: f32,
    pub majorant: f32,
}

/// pbrt-v4's `DDAMajorantIterator`.
pub struct Dda<'g> {
    grid: &'g MajorantGrid,
    t_min: f32,
    t_max: f32,
    voxel: [i32; 3],
    step: [i32; 3],
    limit: [i32; 3],
    next_t: [f32; 3],
    delta_t: [f32; 3],
}

impl<'g> Dda<'g> {
    fn new(grid: &'g MajorantGrid, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Dda<'g> {
        let mut it = Dda {
            grid,
            t_min,
            t_max,
            voxel: [0; 3],
            step: [0; 3],
            limit: [0; 3],
            next_t: [f32::INFINITY; 3],
            delta_t: [f32::INFINITY; 3],
        };
        if !(t_min < t_max) {
            it.t_min = t_max;
            return it;
        }
        let p = o + d * t_min;
        for k in 0..3 {
            let res = grid.res[k];
            let rf = res as f32;
            let g = p[k] * rf; // grid coordinates
            it.voxel[k] = (g.floor() as i32).clamp(0, res - 1);
            let dk = d[k] * rf;
            if dk == 0.0 {
                it.step[k] = 0;
                it.limit[k] = i32::MIN;
                continue;
            }
            it.delta_t[k] = 1.0 / dk.abs();
            if dk > 0.0 {
                it.next_t[k] = t_min + ((it.voxel[k] + 1) as f32 - g) / dk;
                it.step[k] = 1;
                it.limit[k] = res;
            } else {
                it.next_t[k] = t_min + (it.voxel[k] as f32 - g) / dk;
                it.step[k] = -1;
                it.limit[k] = -1;
            }
            // Rounding can put the crossing a hair behind the start.
            it.next_t[k] = it.next_t[k].max(t_min);
        }
        it
    }
}

impl Iterator for Dda<'_> {
    type Item = Segment;

    #[inline]
    fn next(&mut self) -> Option<Segment> {
        if !(self.t_min < self.t_max) {
            return None;
        }
        let axis = if self.next_t[0] < self.next_t[1] {
            if self.next_t[0] < self.next_t[2] {
                0
            } else {
                2
            }
        } else if self.next_t[1] < self.next_t[2] {
            1
        } else {
            2
        };
        let majorant = self.grid.cell(self.voxel[0], self.voxel[1], self.voxel[2]);
        let t_exit = self.t_max.min(self.next_t[axis]);
        let seg = Segment { t0: self.t_min, t1: t_exit, majorant };
        self.t_min = t_exit;
        if self.next_t[axis] >= self.t_max {
            self.t_min = self.t_max;
        }
        self.voxel[axis] += self.step[axis];
        if self.voxel[axis] == self.limit[axis] {
            self.t_min = self.t_max;
        }
        self.next_t[axis] += self.delta_t[axis];
        Some(seg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    #[test]
    fn dda_segments_tile_the_ray_and_match_the_cells() {
        let res = [4u32, 3, 5];
        let cells: Vec<f32> = (0..60).map(|i| i as f32).collect();
        let g = MajorantGrid::from_cells(res, cells);
        let mut s = Sampler::new(7, 0, 0, 0);
        for _ in 0..2000 {
            let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d());
            let mut d = Vec3::new(s.next_1d() - 0.5, s.next_1d() - 0.5, s.next_1d() - 0.5);
            // Some axis-parallel rays too.
            if s.next_1d() < 0.2 {
                d.y = 0.0;
            }
            // Exit of the unit cube along d.
            let mut t1 = f32::INFINITY;
            for k in 0..3 {
                if d[k] > 0.0 {
                    t1 = t1.min((1.0 - o[k]) / d[k]);
                } else if d[k] < 0.0 {
                    t1 = t1.min(-o[k] / d[k]);
                }
            }
            let mut t = 0.0;
            for seg in g.segments(o, d, 0.0, t1) {
                assert!((seg.t0 - t).abs() < 1e-4, "gap: {} after {}", seg.t0, t);
                assert!(seg.t1 >= seg.t0);
                let mid = o + d * (0.5 * (seg.t0 + seg.t1));
                if seg.t1 - seg.t0 > 1e-4 {
                    assert_eq!(seg.majorant, g.at(mid), "segment {seg:?} of ray {o} {d}");
                }
                t = seg.t1;
            }
            assert!((t - t1).abs() < 1e-4 * t1.max(1.0), "ended at {t}, expected {t1}");
        }
    }
}
