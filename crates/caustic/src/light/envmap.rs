//! `envmap` — Mitsuba 3's latitude–longitude environment emitter, importance sampled.
//!
//! | parameter  | type      | default  | meaning                                      |
//! |------------|-----------|----------|----------------------------------------------|
//! | `filename` | string    | —        | radiance image in lat-long format            |
//! | `scale`    | float     | 1.0      | multiplies the radiance                      |
//! | `to_world` | transform | identity | rotates the emitter frame (a rotation only)  |
//! | `mis_compensation` | bool | false | Mitsuba's sampling-only option (Karlík et al. 2019); accepted with a warning, the map is sampled without it |
//!
//! Conventions, as in mitsuba3 `src/emitters/envmap.cpp`:
//! * Local frame with +y up: φ = 2πu, θ = πv and d = (sin φ sin θ, cos θ, −cos φ sin θ), so
//!   u = 0.25 looks along +x, u = 0.5 along +z, and row 0 of the image is the zenith (+y).
//! * Texel (x, y) sits at u = (x + ½)/W (columns wrap around) and v = y/(H − 1): the first and
//!   last rows lie exactly on the poles. Radiance is bilinear between these grid points.
//! * Sampling is piecewise constant over the W × (H − 1) cells of that grid; a cell's weight
//!   is ∫ luminance · sin θ over it, exact for the bilinear luminance. With dω = 2π² sin θ du dv
//!   the solid-angle pdf is pdf_uv / (2π² sin θ); directions exactly on a pole are never
//!   produced and have pdf 0. Mitsuba's warp is piecewise bilinear instead: same support,
//!   slightly different shape.
//!
//! Images smaller than Mitsuba's 2 × 3 still work (a single row is constant in θ); an image
//! whose pixel buffer does not match its size is treated as black, and NaN, infinite or
//! negative texels as black texels.

use super::{infinite_emission_origin, EmissionSample, LightSample};
use crate::geometry::Ray;
use crate::math::{Color, Distribution2D, Transform, INV_2PI, INV_PI, PI};
use crate::texture::Bitmap;
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// 2π²: the Jacobian of (u, v) ↦ direction divided by sin θ.
const TWO_PI_SQUARED: f32 = 2.0 * PI * PI;

#[derive(Clone, Debug)]
pub struct Envmap {
    /// Linear RGB radiance; build with [`Envmap::new`] (the sampling tables derive from it).
    pub bitmap: Arc<Bitmap>,
    pub scale: f32,
    pub to_world: Transform,
    pub scene_center: Vec3,
    pub scene_radius: f32,
    /// Over the W × (H − 1) grid cells, column origin shifted by half a texel.
    distribution: Distribution2D,
    /// ∫ L dω over the sphere, before `scale`.
    integral: Color,
    /// Texel columns W (= cells per row).
    width: usize,
    /// Grid rows (≥ 2); a one-row image is used as two equal rows.
    rows: usize,
}

impl Envmap {
    pub fn new(bitmap: Arc<Bitmap>, scale: f32, to_world: Transform) -> Envmap {
        let usable = bitmap.width > 0 && bitmap.height > 0 && bitmap.data.len() >= bitmap.width * bitmap.height;
        let bitmap = if !usable {
            Arc::new(Bitmap::new(1, 1, vec![Color::BLACK]))
        } else if bitmap.data.iter().any(|c| !c.is_valid()) {
            // NaN, infinite or negative texels (possible in EXR files) would poison every
            // estimate that sees them: replace them by black once, here.
            let data = bitmap.data.iter().map(|c| c.sanitized()).collect();
            Arc::new(Bitmap::new(bitmap.width, bitmap.height, data))
        } else {
            bitmap
        };
        let width = bitmap.width;
        let rows = bitmap.height.max(2);
        let cells_v = rows - 1;
        let dtheta = std::f64::consts::PI / cells_v as f64;
        let cell_measure = 2.0 * std::f64::consts::PI * std::f64::consts::PI / (width * cells_v) as f64;
        let mut weights = Vec::with_capacity(width * cells_v);
        let mut integral = [0.0f64; 3];
        for cy in 0..cells_v {
            let (t0, t1) = (cy as f64 * dtheta, (cy + 1) as f64 * dtheta);
            // Over the cell parameter t ∈ [0,1]: i0 = ∫ sin θ dt, i1 = ∫ t sin θ dt, θ = t0 + tΔ.
            let i0 = (t0.cos() - t1.cos()) / dtheta;
            let i1 = (t1.sin() - t0.sin()) / (dtheta * dtheta) - t1.cos() / dtheta;
            for cx in 0..width {
                let c00 = texel(&bitmap, cx, cy);
                let c10 = texel(&bitmap, cx + 1, cy);
                let c01 = texel(&bitmap, cx, cy + 1);
                let c11 = texel(&bitmap, cx + 1, cy + 1);
                // Mean of the bilinear L · sin θ over the cell: linear in t between the row means.
                let mut mean = [0.0f64; 3];
                for (k, m) in mean.iter_mut().enumerate() {
                    let top = 0.5 * (c00[k] as f64 + c10[k] as f64);
                    let bottom = 0.5 * (c01[k] as f64 + c11[k] as f64);
                    *m = top * (i0 - i1) + bottom * i1;
                    integral[k] += *m * cell_measure;
                }
                let lum = Color::new(mean[0] as f32, mean[1] as f32, mean[2] as f32).luminance();
                weights.push(lum.max(0.0));
            }
        }
        Envmap {
            bitmap,
            scale,
            to_world,
            scene_center: Vec3::ZERO,
            scene_radius: 1.0,
            distribution: Distribution2D::new(&weights, width, cells_v),
            integral: Color::new(integral[0] as f32, integral[1] as f32, integral[2] as f32),
            width,
            rows,
        }
    }

    pub fn set_scene_bounds(&mut self, center: Vec3, radius: f32) {
        self.scene_center = center;
        self.scene_radius = radius;
    }

    /// Radiance seen by a ray travelling along `d` (it arrives from the map along −d).
    #[inline]
    pub fn radiance(&self, d: Vec3) -> Color {
        match direction_to_uv(self.to_world.inv.transform_vector3(d)) {
            Some(uv) => self.eval_uv(uv) * self.scale,
            None => Color::BLACK,
        }
    }

    /// Bilinear lookup between texel centres (mitsuba3 `eval_spectrum`), without `scale`.
    #[inline]
    fn eval_uv(&self, uv: Vec2) -> Color {
        let w = self.width as f32;
        let x = (uv.x * w - 0.5).rem_euclid(w);
        let xi = (x as usize).min(self.width - 1);
        let fx = (x - xi as f32).clamp(0.0, 1.0);
        let y = (uv.y * (self.rows - 1) as f32).clamp(0.0, (self.rows - 1) as f32);
        let yi = (y as usize).min(self.rows - 2);
        let fy = (y - yi as f32).clamp(0.0, 1.0);
        let b = &self.bitmap;
        let top = texel(b, xi, yi) * (1.0 - fx) + texel(b, xi + 1, yi) * fx;
        let bottom = texel(b, xi, yi + 1) * (1.0 - fx) + texel(b, xi + 1, yi + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Samples a direction towards the map in proportion to luminance (solid-angle pdf).
    #[inline]
    pub fn sample_li(&self, u: Vec2) -> Option<LightSample> {
        if self.distribution.integral() <= 0.0 {
            return None;
        }
        let (cell_uv, pdf_uv) = self.distribution.sample(u);
        if pdf_uv.is_nan() || pdf_uv <= 0.0 {
            return None;
        }
        // Cells start at the first texel column, half a texel right of u = 0.
        let mut uv = Vec2::new(cell_uv.x + 0.5 / self.width as f32, cell_uv.y);
        if uv.x >= 1.0 {
            uv.x -= 1.0;
        }
        let (local, sin_theta) = uv_to_direction(uv);
        if sin_theta <= 0.0 {
            return None; // on a pole: zero measure
        }
        let pdf = pdf_uv / (TWO_PI_SQUARED * sin_theta);
        let wi = self.to_world.vector(local).normalize_or_zero();
        if !pdf.is_finite() || wi == Vec3::ZERO {
            return None;
        }
        let radiance = self.eval_uv(uv) * self.scale;
        Some(LightSample { wi, dist: f32::INFINITY, p: Vec3::ZERO, n: Vec3::ZERO, radiance, pdf, is_delta: false })
    }

    /// Solid-angle density of [`Envmap::sample_li`] for the direction `wi` towards the map.
    #[inline]
    pub fn pdf_li(&self, wi: Vec3) -> f32 {
        if self.distribution.integral() <= 0.0 {
            return 0.0;
        }
        let local = self.to_world.inv.transform_vector3(wi).normalize_or_zero();
        let Some(uv) = direction_to_uv(local) else { return 0.0 };
        let sin_theta = (local.x * local.x + local.z * local.z).sqrt();
        if sin_theta <= 0.0 {
            return 0.0;
        }
        let mut x = uv.x - 0.5 / self.width as f32;
        if x < 0.0 {
            x += 1.0;
        }
        let pdf = self.distribution.pdf(Vec2::new(x.clamp(0.0, 1.0), uv.y)) / (TWO_PI_SQUARED * sin_theta);
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }

    /// A ray entering the scene: direction from the map, origin on the disk of the scene's
    /// bounding radius facing it (as mitsuba3 `sample_ray`).
    pub fn sample_emission(&self, u_pos: Vec2, u_dir: Vec2) -> Option<EmissionSample> {
        let ls = self.sample_li(u_dir)?;
        let d = -ls.wi;
        let o = infinite_emission_origin(self.scene_center, self.scene_radius, d, u_pos);
        let pdf_pos = 1.0 / (PI * self.scene_radius * self.scene_radius);
        Some(EmissionSample {
            ray: Ray::new(o, d),
            n: d,
            weight: ls.radiance / (pdf_pos * ls.pdf),
            pdf_pos,
            pdf_dir: ls.pdf,
            delta_pos: false,
            delta_dir: false,
        })
    }

    /// Flux through the scene's bounding disk: π R² ∫ L dω.
    pub fn power(&self) -> Color {
        self.integral * (self.scale * PI * self.scene_radius * self.scene_radius)
    }
}

/// Texel with wrapping columns and clamped rows.
#[inline]
fn texel(b: &Bitmap, x: usize, y: usize) -> Color {
    b.data[y.min(b.height - 1) * b.width + x % b.width]
}

/// (u, v) ↦ local direction and sin θ (mitsuba3 `uv_to_direction`).
#[inline]
fn uv_to_direction(uv: Vec2) -> (Vec3, f32) {
    let (sin_theta, cos_theta) = (PI * uv.y).sin_cos();
    let (sin_phi, cos_phi) = (2.0 * PI * uv.x).sin_cos();
    (Vec3::new(sin_phi * sin_theta, cos_theta, -cos_phi * sin_theta), sin_theta.max(0.0))
}

/// Local direction ↦ (u, v) ∈ [0,1)×[0,1] (mitsuba3 `direction_to_uv`, u wrapped).
#[inline]
fn direction_to_uv(d: Vec3) -> Option<Vec2> {
    let len = d.length();
    if !len.is_finite() || len <= 0.0 {
        return None;
    }
    let d = d / len;
    let mut u = d.x.atan2(-d.z) * INV_2PI;
    if u < 0.0 {
        u += 1.0;
    }
    if u >= 1.0 {
        u = 0.0;
    }
    Some(Vec2::new(u, d.y.clamp(-1.0, 1.0).acos() * INV_PI))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    fn diff(a: Color, b: Color) -> f32 {
        let d = a - b;
        d.r.abs().max(d.g.abs()).max(d.b.abs())
    }

    fn gradient_map(w: usize, h: usize) -> Arc<Bitmap> {
        let data = (0..w * h).map(|i| Color::new(1.0 + (i % w) as f32, 0.5 + (i / w) as f32, 0.25)).collect();
        Arc::new(Bitmap::new(w, h, data))
    }

    #[test]
    fn direction_mapping_follows_mitsuba() {
        let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-5;
        assert!(close(uv_to_direction(Vec2::new(0.5, 0.5)).0, Vec3::Z));
        assert!(close(uv_to_direction(Vec2::new(0.25, 0.5)).0, Vec3::X));
        assert!(close(uv_to_direction(Vec2::new(0.0, 0.5)).0, -Vec3::Z));
        assert!(close(uv_to_direction(Vec2::new(0.3, 0.0)).0, Vec3::Y));
        let mut s = Sampler::new(5, 0, 0, 0);
        for _ in 0..1000 {
            let uv = s.next_2d() * Vec2::new(1.0, 0.98) + Vec2::new(0.0, 0.01);
            let back = direction_to_uv(uv_to_direction(uv).0).unwrap();
            let du = (back.x - uv.x).abs();
            assert!(du.min(1.0 - du) < 1e-4 && (back.y - uv.y).abs() < 1e-4, "{uv} -> {back}");
        }
    }

    #[test]
    fn texel_centres_return_texel_values_and_poles_hold_the_first_and_last_rows() {
        let (w, h) = (4, 3);
        let map = gradient_map(w, h);
        let env = Envmap::new(map.clone(), 2.0, Transform::IDENTITY);
        for y in 0..h {
            for x in 0..w {
                let uv = Vec2::new((x as f32 + 0.5) / w as f32, y as f32 / (h - 1) as f32);
                let want = map.data[y * w + x];
                assert!(diff(env.eval_uv(uv), want) < 1e-5, "texel ({x},{y})");
                if y > 0 && y + 1 < h {
                    // Off the poles the direction round trip keeps u as well.
                    assert!(diff(env.radiance(uv_to_direction(uv).0), want * 2.0) < 1e-4, "texel ({x},{y})");
                }
            }
        }
        // Every direction on a pole sees the first (zenith) or last row.
        let (up, down) = (env.radiance(Vec3::Y) * 0.5, env.radiance(-Vec3::Y) * 0.5);
        assert!((1.0..=4.0).contains(&up.r) && (up.g - 0.5).abs() < 1e-5, "{up:?}");
        assert!((1.0..=4.0).contains(&down.r) && (down.g - 2.5).abs() < 1e-5, "{down:?}");
        // Halfway between the last and the first column the lookup wraps around.
        let d = uv_to_direction(Vec2::new(0.0, 0.5)).0;
        let want = (map.data[w + w - 1] + map.data[w]) * 0.5 * 2.0;
        assert!(diff(env.radiance(d), want) < 1e-4);
    }

    #[test]
    fn sampled_pdf_and_radiance_match_the_lookups() {
        let rot = Transform::rotate(Vec3::new(1.0, 2.0, 0.5), 37.0).unwrap();
        let env = Envmap::new(gradient_map(7, 5), 1.5, rot);
        let mut s = Sampler::new(9, 0, 0, 0);
        for _ in 0..10_000 {
            let Some(ls) = env.sample_li(s.next_2d()) else { continue };
            let pdf = env.pdf_li(ls.wi);
            assert!((pdf - ls.pdf).abs() <= 2e-3 * ls.pdf, "pdf {pdf} vs {}", ls.pdf);
            let l = env.radiance(ls.wi);
            assert!(diff(l, ls.radiance) <= 1e-3 * l.max_component());
        }
    }

    #[test]
    fn constant_map_integrates_to_four_pi() {
        let env = Envmap::new(Arc::new(Bitmap::new(5, 4, vec![Color::splat(0.5); 20])), 3.0, Transform::IDENTITY);
        assert!((env.integral.r - 0.5 * 4.0 * PI).abs() < 1e-4, "{:?}", env.integral);
        let mut env = env;
        env.set_scene_bounds(Vec3::ONE, 2.0);
        let want = 0.5 * 3.0 * 4.0 * PI * PI * 4.0;
        assert!((env.power().g - want).abs() < 1e-3 * want);
    }

    #[test]
    fn poles_and_black_maps_give_no_samples_and_zero_pdf() {
        let env = Envmap::new(gradient_map(4, 3), 1.0, Transform::IDENTITY);
        assert_eq!(env.pdf_li(Vec3::Y), 0.0);
        assert_eq!(env.pdf_li(-Vec3::Y), 0.0);
        assert!(env.pdf_li(Vec3::new(1e-3, 1.0, 0.0)).is_finite());
        if let Some(ls) = env.sample_li(Vec2::ZERO) {
            assert!(ls.pdf.is_finite() && ls.pdf > 0.0);
        }
        let black = Envmap::new(Arc::new(Bitmap::new(3, 3, vec![Color::BLACK; 9])), 1.0, Transform::IDENTITY);
        assert!(black.sample_li(Vec2::splat(0.3)).is_none());
        assert!(black.sample_emission(Vec2::splat(0.3), Vec2::splat(0.3)).is_none());
        assert_eq!(black.pdf_li(Vec3::X), 0.0);
        assert_eq!(black.power(), Color::BLACK);
    }

    #[test]
    fn degenerate_bitmaps_do_not_panic() {
        let one_row = Envmap::new(Arc::new(Bitmap::new(3, 1, vec![Color::WHITE; 3])), 1.0, Transform::IDENTITY);
        assert!(diff(one_row.radiance(Vec3::Y), Color::WHITE) < 1e-6);
        assert!(one_row.sample_li(Vec2::splat(0.4)).is_some());
        let single = Envmap::new(Arc::new(Bitmap::new(1, 1, vec![Color::WHITE])), 1.0, Transform::IDENTITY);
        assert!((single.integral.r - 4.0 * PI).abs() < 1e-4);
        for bad in [Bitmap::new(0, 0, vec![]), Bitmap::new(4, 4, vec![Color::WHITE; 3])] {
            let env = Envmap::new(Arc::new(bad), 1.0, Transform::IDENTITY);
            assert_eq!(env.radiance(Vec3::X), Color::BLACK);
            assert!(env.sample_li(Vec2::splat(0.5)).is_none());
        }
        let bad_texels =
            vec![Color::new(f32::NAN, 1.0, 1.0), Color::splat(f32::INFINITY), Color::splat(-1.0), Color::WHITE];
        let env = Envmap::new(Arc::new(Bitmap::new(2, 2, bad_texels)), 1.0, Transform::IDENTITY);
        assert!(env.power().is_valid() && env.power().r > 0.0);
        let mut s = Sampler::new(3, 0, 0, 0);
        for _ in 0..1000 {
            let d = crate::math::warp::square_to_uniform_sphere(s.next_2d());
            assert!(env.radiance(d).is_valid());
        }
        let env = Envmap::new(gradient_map(4, 3), 1.0, Transform::IDENTITY);
        assert_eq!(env.radiance(Vec3::ZERO), Color::BLACK);
        assert_eq!(env.radiance(Vec3::NAN), Color::BLACK);
        assert_eq!(env.pdf_li(Vec3::NAN), 0.0);
    }
}
