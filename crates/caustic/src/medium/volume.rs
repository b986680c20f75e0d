//! Volumes: the 3D textures of Mitsuba 3 that give a heterogeneous medium its `sigma_t` and
//! `albedo` (`src/volumes/const.cpp`, `src/volumes/grid.cpp`, `src/render/volumegrid.cpp`).
//!
//! | plugin        | parameter       | default     | meaning                                        |
//! |---------------|-----------------|-------------|------------------------------------------------|
//! | `constvolume` | `value`         | 1           | float or rgb, the same everywhere              |
//! | `gridvolume`  | `filename`      | (required)  | a Mitsuba `.vol` file (below)                  |
//! |               | `filter_type`   | `trilinear` | `trilinear` or `nearest`                       |
//! |               | `wrap_mode`     | `clamp`     | `clamp`, `repeat` or `mirror` (per tap)        |
//! |               | `to_world`      | identity    | places the unit cube [0, 1]³ of the grid       |
//! |               | `use_grid_bbox` | false       | map the file's bounding box to the unit cube   |
//! |               | `max_value`     | data max    | Mitsuba's majorant override (checked here)     |
//! | both          | `to_world`      | identity    | the volume's domain is `to_world`·[0, 1]³      |
//!
//! Lookup convention (Dr.Jit's `Texture3f`, `texture_impl.h`, `tex_eval`): a local point
//! `p ∈ [0, 1]³` maps to voxel coordinates `p·res − ½` for trilinear filtering (voxel
//! centres at `(i + ½)/res`, the 8 taps `⌊·⌋` and `⌊·⌋ + 1`) and `p·res` for nearest
//! (voxel `⌊p·res⌋`); the wrap mode applies to each integer tap: clamp to `[0, res − 1]`,
//! repeat (Euclidean modulo), mirror (period `2·res`, edge voxel repeated). Within half a
//! voxel of the boundary the trilinear taps therefore reach the wrapped neighbours.
//!
//! `.vol` format (little endian, `VolumeGrid::read`): `VOL`, version byte 3, i32 encoding 1
//! (float32), i32 x, y, z resolution, i32 channel count, 6 f32 bounding box (xmin, ymin,
//! zmin, xmax, ymax, zmax), then `x·y·z·channels` f32 with
//! `data[((z·yres + y)·xres + x)·channels + c]`. Mitsuba reads 1, 3 or 6 channels; a medium
//! takes 1 or 3 (6 are refused by name). Mitsuba does not check the file length: a file
//! shorter or longer than its header says is an error here.
//!
//! Storage: the voxels as f32 (4 B per voxel channel; the data of the file, nothing else).

use crate::math::{Color, Transform};
use glam::{Affine3A, Mat4, Vec3};
use std::path::Path;

/// `filter_type` of a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterType {
    Trilinear,
    Nearest,
}

/// `wrap_mode` of a grid (applied per integer tap, as Dr.Jit does).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapMode {
    Clamp,
    Repeat,
    Mirror,
}

impl WrapMode {
    #[inline]
    fn wrap(self, i: i32, res: i32) -> i32 {
        match self {
            WrapMode::Clamp => i.clamp(0, res - 1),
            WrapMode::Repeat => i.rem_euclid(res),
            WrapMode::Mirror => {
                let m = i.rem_euclid(2 * res);
                if m < res {
                    m
                } else {
                    2 * res - 1 - m
                }
            }
        }
    }
}

/// The contents of a `.vol` file.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeGrid {
    /// Voxels along x, y, z.
    pub res: [u32; 3],
    /// 1 or 3 (6 is read but no medium takes it).
    pub channels: u32,
    pub bbox_min: Vec3,
    pub bbox_max: Vec3,
    /// `data[((z·yres + y)·xres + x)·channels + c]`.
    pub data: Vec<f32>,
}

const HEADER_BYTES: usize = 48;

impl VolumeGrid {
    /// Reads a `.vol` file; every failure names the file and what is wrong (a message the
    /// loader places at its element: this layer sits below the scene and its error type).
    pub fn read(path: &Path) -> Result<VolumeGrid, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read volume grid: {e}", path.display()))?;
        VolumeGrid::parse(&bytes).map_err(|message| format!("{}: {message}", path.display()))
    }

    /// Parses the bytes of a `.vol` file; the error says what is wrong.
    pub fn parse(bytes: &[u8]) -> Result<VolumeGrid, String> {
        if bytes.len() < 4 || &bytes[0..3] != b"VOL" {
            return Err("not a Mitsuba volume grid: the file does not start with 'VOL'".into());
        }
        if bytes[3] != 3 {
            return Err(format!("unsupported .vol version {} (only version 3 is supported)", bytes[3]));
        }
        if bytes.len() < HEADER_BYTES {
            return Err(format!("truncated .vol header: {} bytes, the header alone takes {HEADER_BYTES}", bytes.len()));
        }
        let i32_at = |o: usize| i32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        let f32_at = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        let encoding = i32_at(4);
        if encoding != 1 {
            return Err(format!("unsupported .vol encoding {encoding} (only 1 = float32 is supported)"));
        }
        let (x, y, z, c) = (i32_at(8), i32_at(12), i32_at(16), i32_at(20));
        if x <= 0 || y <= 0 || z <= 0 {
            return Err(format!("invalid .vol resolution {x} × {y} × {z} (each must be ≥ 1)"));
        }
        if !matches!(c, 1 | 3 | 6) {
            return Err(format!("invalid .vol channel count {c} (expected 1, 3 or 6)"));
        }
        let bbox_min = Vec3::new(f32_at(24), f32_at(28), f32_at(32));
        let bbox_max = Vec3::new(f32_at(36), f32_at(40), f32_at(44));
        let count = (x as u64) * (y as u64) * (z as u64) * (c as u64);
        let expected = HEADER_BYTES as u64 + 4 * count;
        let have = bytes.len() as u64;
        if have < expected {
            return Err(format!(
                "truncated .vol file: {have} bytes, the header ({x} × {y} × {z} voxels, {c} channels) needs {expected}"
            ));
        }
        if have > expected {
            return Err(format!(
                "size disagrees with the .vol header: {have} bytes, the header ({x} × {y} × {z} voxels, {c} channels) gives {expected}"
            ));
        }
        let data =
            bytes[HEADER_BYTES..].chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        Ok(VolumeGrid { res: [x as u32, y as u32, z as u32], channels: c as u32, bbox_min, bbox_max, data })
    }

    /// The bytes of the `.vol` file of this grid (Mitsuba's `VolumeGrid::write`).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER_BYTES + 4 * self.data.len());
        out.extend_from_slice(b"VOL");
        out.push(3);
        for v in [1, self.res[0] as i32, self.res[1] as i32, self.res[2] as i32, self.channels as i32] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in self.bbox_min.to_array().into_iter().chain(self.bbox_max.to_array()) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for v in &self.data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_bytes())
    }

    /// Mitsuba's `bbox_transform`: the file's bounding box onto the unit cube.
    fn bbox_transform(&self) -> Option<Mat4> {
        let ext = self.bbox_max - self.bbox_min;
        if !(ext.min_element() > 0.0) || !ext.is_finite() || !self.bbox_min.is_finite() {
            return None;
        }
        Some(Mat4::from_scale(ext.recip()) * Mat4::from_translation(-self.bbox_min))
    }
}

/// `constvolume`: one value everywhere in `to_world`·[0, 1]³.
#[derive(Clone, Debug)]
pub struct ConstVolume {
    pub value: Color,
}

/// `gridvolume`: a voxel grid sampled in Mitsuba's convention (module docs).
#[derive(Clone, Debug)]
pub struct GridVolume {
    res: [i32; 3],
    res_f: Vec3,
    channels: usize,
    /// Voxel values, x fastest, channels interleaved (f32: 4 B per voxel channel).
    data: Box<[f32]>,
    pub filter: FilterType,
    pub wrap: WrapMode,
    /// Largest value over all voxels and channels (or `max_value`), Mitsuba's `max()`.
    max: f32,
    min: f32,
}

impl GridVolume {
    /// A grid of a `.vol` file's contents; 6-channel data is refused (no medium reads it).
    pub fn new(grid: VolumeGrid, filter: FilterType, wrap: WrapMode) -> Result<GridVolume, String> {
        if grid.channels != 1 && grid.channels != 3 {
            return Err(format!("a medium's volume takes 1 or 3 channels, the grid has {}", grid.channels));
        }
        let mut max = f32::NEG_INFINITY;
        let mut min = f32::INFINITY;
        for &v in &grid.data {
            if !v.is_finite() {
                return Err(format!("the grid holds a non-finite value ({v})"));
            }
            max = max.max(v);
            min = min.min(v);
        }
        let res = [grid.res[0] as i32, grid.res[1] as i32, grid.res[2] as i32];
        Ok(GridVolume {
            res,
            res_f: Vec3::new(res[0] as f32, res[1] as f32, res[2] as f32),
            channels: grid.channels as usize,
            data: grid.data.into_boxed_slice(),
            filter,
            wrap,
            max,
            min,
        })
    }

    pub fn resolution(&self) -> [u32; 3] {
        [self.res[0] as u32, self.res[1] as u32, self.res[2] as u32]
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Bytes held by the voxel data.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(&*self.data)
    }

    #[inline]
    fn fetch(&self, x: i32, y: i32, z: i32) -> Color {
        let i = ((z as usize * self.res[1] as usize + y as usize) * self.res[0] as usize + x as usize) * self.channels;
        if self.channels == 1 {
            Color::splat(self.data[i])
        } else {
            Color::new(self.data[i], self.data[i + 1], self.data[i + 2])
        }
    }

    /// The value at a local point (unit cube), Dr.Jit's `tex_eval`.
    #[inline]
    pub fn eval_local(&self, p: Vec3) -> Color {
        if self.channels == 1 {
            return Color::splat(self.eval_local_1(p));
        }
        let w = self.wrap;
        let [rx, ry, rz] = self.res;
        match self.filter {
            FilterType::Nearest => {
                let q = p * self.res_f;
                let (x, y, z) = (q.x.floor() as i32, q.y.floor() as i32, q.z.floor() as i32);
                self.fetch(w.wrap(x, rx), w.wrap(y, ry), w.wrap(z, rz))
            }
            FilterType::Trilinear => {
                let ([x0, x1, y0, y1, z0, z1], t) = self.trilinear_taps(p);
                let lx = |y: i32, z: i32| self.fetch(x0, y, z) * (1.0 - t.x) + self.fetch(x1, y, z) * t.x;
                let c0 = lx(y0, z0) * (1.0 - t.y) + lx(y1, z0) * t.y;
                let c1 = lx(y0, z1) * (1.0 - t.y) + lx(y1, z1) * t.y;
                c0 * (1.0 - t.z) + c1 * t.z
            }
        }
    }

    /// The eight taps of a trilinear lookup at the local point `p` (voxel centres at
    /// (i + ½)/res, each index wrapped): x0, x1, y0, y1, z0, z1 and the fractions.
    #[inline]
    fn trilinear_taps(&self, p: Vec3) -> ([i32; 6], Vec3) {
        let (w, [rx, ry, rz]) = (self.wrap, self.res);
        let q = p * self.res_f - Vec3::splat(0.5);
        let f = q.floor();
        let t = q - f;
        let (x, y, z) = (f.x as i32, f.y as i32, f.z as i32);
        ([w.wrap(x, rx), w.wrap(x + 1, rx), w.wrap(y, ry), w.wrap(y + 1, ry), w.wrap(z, rz), w.wrap(z + 1, rz)], t)
    }

    /// [`GridVolume::eval_local`] of a one-channel grid, in scalar arithmetic.
    #[inline]
    fn eval_local_1(&self, p: Vec3) -> f32 {
        let w = self.wrap;
        let [rx, ry, rz] = self.res;
        let at = |x: i32, y: i32, z: i32| self.data[(z as usize * ry as usize + y as usize) * rx as usize + x as usize];
        match self.filter {
            FilterType::Nearest => {
                let q = p * self.res_f;
                at(w.wrap(q.x.floor() as i32, rx), w.wrap(q.y.floor() as i32, ry), w.wrap(q.z.floor() as i32, rz))
            }
            FilterType::Trilinear => {
                let ([x0, x1, y0, y1, z0, z1], t) = self.trilinear_taps(p);
                let lx = |y: i32, z: i32| at(x0, y, z) + (at(x1, y, z) - at(x0, y, z)) * t.x;
                let c0 = lx(y0, z0) + (lx(y1, z0) - lx(y0, z0)) * t.y;
                let c1 = lx(y0, z1) + (lx(y1, z1) - lx(y0, z1)) * t.y;
                c0 + (c1 - c0) * t.z
            }
        }
    }

    /// The largest channel value any lookup inside the local box `[lo, hi]` can return: the
    /// maximum over every voxel one of its taps reaches (conservative for trilinear
    /// filtering, whose result is a convex combination of its taps).
    pub fn max_over_box(&self, lo: Vec3, hi: Vec3) -> f32 {
        let (a, b) = match self.filter {
            FilterType::Trilinear => ((lo * self.res_f - 0.5).floor(), (hi * self.res_f - 0.5).floor() + 1.0),
            FilterType::Nearest => ((lo * self.res_f).floor(), (hi * self.res_f).floor()),
        };
        let mut m = f32::NEG_INFINITY;
        let range = |k: usize| {
            // A box wider than a period reaches every voxel along that axis.
            let (a, b) = (a[k] as i64, b[k] as i64);
            if b - a + 1 >= 2 * self.res[k] as i64 {
                (0, self.res[k] as i64 - 1, true)
            } else {
                (a, b, false)
            }
        };
        let (rx, ry, rz) = (range(0), range(1), range(2));
        let w = |i: i64, k: usize, full: bool| if full { i as i32 } else { self.wrap.wrap(i as i32, self.res[k]) };
        for z in rz.0..=rz.1 {
            let zz = w(z, 2, rz.2);
            for y in ry.0..=ry.1 {
                let yy = w(y, 1, ry.2);
                for x in rx.0..=rx.1 {
                    let c = self.fetch(w(x, 0, rx.2), yy, zz);
                    m = m.max(c.max_component());
                }
            }
        }
        m
    }
}

/// What a volume is made of.
#[derive(Clone, Debug)]
pub enum VolumeData {
    Const(ConstVolume),
    Grid(GridVolume),
}

/// A volume: its data and where it sits (world → unit cube).
#[derive(Clone, Debug)]
pub struct Volume {
    pub data: VolumeData,
    /// World → local (the unit cube [0, 1]³ is the volume's domain).
    to_local: Affine3A,
    /// Mitsuba's `max()`: the largest value (over channels) the volume holds, or `max_value`.
    max: f32,
}

impl Volume {
    /// `constvolume` (Mitsuba places it in `to_world`·[0, 1]³ too).
    pub fn constant(value: Color, to_world: &Transform) -> Volume {
        Volume {
            data: VolumeData::Const(ConstVolume { value }),
            to_local: Affine3A::from_mat4(to_world.inv),
            max: value.max_component(),
        }
    }

    /// `gridvolume` from a grid: `use_grid_bbox` maps the file's bounding box (in the
    /// `to_world` frame) onto the unit cube; `max_value` replaces Mitsuba's `max()` and must
    /// not be below the data (it would be a majorant below the density: biased).
    pub fn grid(
        grid: VolumeGrid,
        filter: FilterType,
        wrap: WrapMode,
        to_world: &Transform,
        use_grid_bbox: bool,
        max_value: Option<f32>,
    ) -> Result<Volume, String> {
        let mut to_local = to_world.inv;
        if use_grid_bbox {
            let b = grid.bbox_transform().ok_or_else(|| {
                format!(
                    "use_grid_bbox: the grid's bounding box {} – {} is empty or not finite",
                    grid.bbox_min, grid.bbox_max
                )
            })?;
            to_local = b * to_local;
        }
        let g = GridVolume::new(grid, filter, wrap)?;
        let mut max = g.max;
        if let Some(m) = max_value {
            if !(m >= g.max) {
                return Err(format!(
                    "max_value {m} is below the largest value of the grid ({}): a majorant below the density",
                    g.max
                ));
            }
            max = m;
        }
        Ok(Volume { data: VolumeData::Grid(g), to_local: Affine3A::from_mat4(to_local), max })
    }

    /// World → local transform (the unit cube is the domain).
    #[inline]
    pub fn to_local(&self) -> &Affine3A {
        &self.to_local
    }

    /// The value at a world point (the data's wrap mode outside the unit cube).
    #[inline]
    pub fn eval(&self, p: Vec3) -> Color {
        match &self.data {
            VolumeData::Const(c) => c.value,
            VolumeData::Grid(g) => g.eval_local(self.to_local.transform_point3(p)),
        }
    }

    /// The value at a local point.
    #[inline]
    pub fn eval_local(&self, p: Vec3) -> Color {
        match &self.data {
            VolumeData::Const(c) => c.value,
            VolumeData::Grid(g) => g.eval_local(p),
        }
    }

    /// Mitsuba's `max()`.
    pub fn max(&self) -> f32 {
        self.max
    }

    /// The smallest channel value the volume holds.
    pub fn min(&self) -> f32 {
        match &self.data {
            VolumeData::Const(c) => c.value.min_component(),
            VolumeData::Grid(g) => g.min,
        }
    }

    /// Largest channel value of lookups inside the local box `[lo, hi]`.
    pub fn max_over_box(&self, lo: Vec3, hi: Vec3) -> f32 {
        match &self.data {
            VolumeData::Const(c) => c.value.max_component(),
            VolumeData::Grid(g) => g.max_over_box(lo, hi),
        }
    }

    /// World-space bounding box of the domain `to_world`·[0, 1]³ (Mitsuba's `update_bbox`).
    pub fn bbox(&self) -> (Vec3, Vec3) {
        let to_world = self.to_local.inverse();
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for i in 0..8 {
            let c = Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
            let w = to_world.transform_point3(c);
            lo = lo.min(w);
            hi = hi.max(w);
        }
        (lo, hi)
    }

    /// Bytes of voxel data.
    pub fn memory_bytes(&self) -> usize {
        match &self.data {
            VolumeData::Const(_) => 0,
            VolumeData::Grid(g) => g.memory_bytes(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp_grid(res: [u32; 3], channels: u32) -> VolumeGrid {
        let mut data = Vec::new();
        for z in 0..res[2] {
            for y in 0..res[1] {
                for x in 0..res[0] {
                    for c in 0..channels {
                        data.push((x + 10 * y + 100 * z) as f32 + 1000.0 * c as f32);
                    }
                }
            }
        }
        VolumeGrid { res, channels, bbox_min: Vec3::new(-1.0, 0.0, 2.0), bbox_max: Vec3::new(1.0, 3.0, 4.0), data }
    }

    #[test]
    fn vol_round_trip_and_layout_x_fastest() {
        let g = ramp_grid([3, 2, 4], 3);
        let bytes = g.to_bytes();
        assert_eq!(bytes.len(), 48 + 4 * 3 * 2 * 4 * 3);
        assert_eq!(VolumeGrid::parse(&bytes).unwrap(), g);
        let v = GridVolume::new(g, FilterType::Nearest, WrapMode::Clamp).unwrap();
        // Voxel (x=2, y=1, z=3): value 2 + 10 + 300 in channel 0, +1000 per channel.
        let p = Vec3::new(2.5 / 3.0, 1.5 / 2.0, 3.5 / 4.0);
        assert_eq!(v.eval_local(p), Color::new(312.0, 1312.0, 2312.0));
    }

    #[test]
    fn trilinear_uses_voxel_centres() {
        let v = GridVolume::new(ramp_grid([4, 4, 4], 1), FilterType::Trilinear, WrapMode::Clamp).unwrap();
        // Exactly at a voxel centre: the voxel itself.
        let c = |i: f32| (i + 0.5) / 4.0;
        assert_eq!(v.eval_local(Vec3::new(c(1.0), c(2.0), c(3.0))).r, 1.0 + 20.0 + 300.0);
        // Half-way between centres 1 and 2 along x.
        assert!((v.eval_local(Vec3::new(0.5, c(0.0), c(0.0))).r - 1.5).abs() < 1e-5);
        // Clamp: below the first centre the edge voxel holds.
        assert_eq!(v.eval_local(Vec3::new(0.0, c(0.0), c(0.0))).r, 0.0);
    }

    #[test]
    fn wrap_modes_per_tap() {
        assert_eq!(WrapMode::Clamp.wrap(-1, 4), 0);
        assert_eq!(WrapMode::Repeat.wrap(-1, 4), 3);
        assert_eq!(WrapMode::Repeat.wrap(9, 4), 1);
        assert_eq!(WrapMode::Mirror.wrap(-1, 4), 0);
        assert_eq!(WrapMode::Mirror.wrap(4, 4), 3);
        assert_eq!(WrapMode::Mirror.wrap(-5, 4), 3);
        assert_eq!(WrapMode::Mirror.wrap(8, 4), 0);
    }

    #[test]
    fn max_over_box_bounds_every_lookup() {
        let g = ramp_grid([5, 3, 4], 1);
        for wrap in [WrapMode::Clamp, WrapMode::Repeat, WrapMode::Mirror] {
            for filter in [FilterType::Trilinear, FilterType::Nearest] {
                let v = GridVolume::new(g.clone(), filter, wrap).unwrap();
                let (lo, hi) = (Vec3::new(0.0, 0.25, 0.5), Vec3::new(0.3, 0.5, 1.0));
                let m = v.max_over_box(lo, hi);
                let mut seen = f32::NEG_INFINITY;
                for i in 0..=20 {
                    for j in 0..=20 {
                        for k in 0..=20 {
                            let t = Vec3::new(i as f32, j as f32, k as f32) / 20.0;
                            seen = seen.max(v.eval_local(lo + (hi - lo) * t).r);
                        }
                    }
                }
                assert!(seen <= m, "{filter:?} {wrap:?}: lookup {seen} above the box maximum {m}");
                assert!(m <= g.data.iter().cloned().fold(0.0, f32::max));
            }
        }
    }

    #[test]
    fn bad_files_are_named_errors() {
        let g = ramp_grid([2, 2, 2], 1);
        let good = g.to_bytes();
        let err = |b: &[u8]| VolumeGrid::parse(b).unwrap_err();
        assert!(err(&good[..40]).contains("truncated .vol header"));
        assert!(err(&good[..good.len() - 4]).contains("truncated .vol file"));
        let mut long = good.clone();
        long.extend_from_slice(&[0; 4]);
        assert!(err(&long).contains("size disagrees"));
        let mut v = good.clone();
        v[3] = 2;
        assert!(err(&v).contains("version 2"));
        let mut e = good.clone();
        e[4] = 2;
        assert!(err(&e).contains("encoding 2"));
        assert!(err(b"PNG...").contains("'VOL'"));
        let mut c = good.clone();
        c[20] = 2;
        assert!(err(&c).contains("channel count 2"));
        let dir = std::env::temp_dir().join(format!("caustic-vol-{}", std::process::id()));
        let missing = dir.join("missing.vol");
        let msg = VolumeGrid::read(&missing).unwrap_err().to_string();
        assert!(msg.contains("missing.vol") && msg.contains("cannot read"), "{msg}");
    }

    #[test]
    fn max_value_below_the_data_is_refused() {
        let g = ramp_grid([2, 2, 2], 1);
        let e =
            Volume::grid(g.clone(), FilterType::Trilinear, WrapMode::Clamp, &Transform::IDENTITY, false, Some(10.0))
                .unwrap_err();
        assert!(e.contains("majorant below the density"), "{e}");
        let v =
            Volume::grid(g, FilterType::Trilinear, WrapMode::Clamp, &Transform::IDENTITY, true, Some(1000.0)).unwrap();
        assert_eq!(v.max(), 1000.0);
        // use_grid_bbox: the file's box [-1,1]×[0,3]×[2,4] is the domain.
        let (lo, hi) = v.bbox();
        assert!((lo - Vec3::new(-1.0, 0.0, 2.0)).length() < 1e-5 && (hi - Vec3::new(1.0, 3.0, 4.0)).length() < 1e-5);
        assert_eq!(v.eval(Vec3::new(0.5, 2.9, 3.9)).r, 111.0);
    }
}
