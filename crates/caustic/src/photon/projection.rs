//! Projection maps (Jensen 2001, ch. 5.2.1): caustic photons are emitted only towards the
//! specular objects, by sampling a mixture of the cones that the specular shapes' bounding
//! spheres subtend from the emission point, and weighted by the mixture's density. Moved out
//! of [`super::tracer`], which emits through [`ProjectionMap`] when the caustic map is traced.

use super::differential::EmissionSpread;
use super::tracer::is_specular;
use crate::bsdf::Bsdf;
use crate::geometry::Ray;
use crate::light::Light;
use crate::math::{warp, Color, Distribution1D, Frame, PI};
use crate::scene::Scene;
use crate::shape::Geometry;
use glam::{Vec2, Vec3};

/// A specular shape's bounding sphere: a target of projected emission.
#[derive(Clone, Copy, Debug)]
struct Target {
    center: Vec3,
    radius: f32,
    shape: u32,
}

/// The cone of directions from a point towards a target's bounding sphere.
#[derive(Clone, Copy, Debug)]
struct Cone {
    axis: Vec3,
    cos_max: f32,
    /// 1 − cos_max, computed as sin²/(1 + cos) so that small, distant targets keep precision.
    one_minus_cos: f32,
}

impl Cone {
    fn towards(p: Vec3, t: &Target) -> Cone {
        let to = t.center - p;
        let d2 = to.length_squared();
        let r2 = t.radius * t.radius;
        if d2 <= r2 {
            // Inside the bounding sphere: every direction may hit the target.
            return Cone { axis: Vec3::Z, cos_max: -1.0, one_minus_cos: 2.0 };
        }
        let sin2 = r2 / d2;
        let cos_max = (1.0 - sin2).max(0.0).sqrt();
        Cone { axis: to / d2.sqrt(), cos_max, one_minus_cos: sin2 / (1.0 + cos_max) }
    }

    #[inline]
    fn solid_angle(&self) -> f32 {
        2.0 * PI * self.one_minus_cos
    }

    #[inline]
    fn contains(&self, d: Vec3) -> bool {
        d.dot(self.axis) >= self.cos_max
    }

    /// Uniform direction in the cone (as `warp::square_to_uniform_cone`, with 1 − cos kept).
    fn sample(&self, u: Vec2) -> Vec3 {
        let z = 1.0 - u.x * self.one_minus_cos;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * PI * u.y;
        Frame::from_normal(self.axis).to_world(Vec3::new(r * phi.cos(), r * phi.sin(), z)).normalize()
    }
}

/// Where projected emission starts: a point on a light with what restricts its directions.
#[derive(Clone, Copy, Debug)]
struct EmissionPoint {
    p: Vec3,
    /// Front-face normal of a one-sided area emitter.
    n: Option<Vec3>,
    /// The emitter's own shape (never a target of itself).
    own_shape: Option<u32>,
    /// Spot light: (forward axis, cutoff angle); targets outside the beam are skipped.
    spot: Option<(Vec3, f32)>,
}

impl EmissionPoint {
    /// The cone's selection weight (its solid angle), 0 when no direction of it can carry
    /// flux: the emitter's own shape, a sphere wholly behind a one-sided emitter, a sphere
    /// outside a spot's beam. The weights depend on the point only, so sampling and pdf agree.
    fn weight(&self, t: &Target, cone: &Cone) -> f32 {
        if self.own_shape == Some(t.shape) {
            return 0.0;
        }
        if let Some(n) = self.n {
            if (t.center - self.p).dot(n) <= -t.radius {
                return 0.0;
            }
        }
        if let Some((fwd, cutoff)) = self.spot {
            if cone.cos_max > -1.0 {
                let half = cone.cos_max.clamp(-1.0, 1.0).acos();
                let between = fwd.dot(cone.axis).clamp(-1.0, 1.0).acos();
                if between > cutoff + half {
                    return 0.0;
                }
            }
        }
        cone.solid_angle()
    }
}

/// Jensen's projection map in its practical form (Jensen 2001, §5.1.3; Jensen & Christensen
/// 2000): caustic photons are emitted only towards the bounding spheres of specular shapes.
///
/// * Point, spot and area lights: at the emission point, one target cone is chosen with
///   probability Ω_j/W (its solid angle over the sum W of the cones' solid angles) and a
///   direction drawn uniformly in it. The direction's density is the mixture
///   Σ_j (Ω_j/W)·[d ∈ cone_j]/Ω_j = #{j : d ∈ cone_j}/W, which counts overlapping cones
///   (balance of the one-sample mixture, Veach 1997, §9.2.2). Flux Φ₀ = Le·|cos|/(pdf_pos·pdf_dir)/pmf,
///   zero on the back side of a one-sided emitter.
/// * Directional lights: the unprojected origin lies on a disk of the scene's radius facing
///   the light; here it is drawn in the projections of the targets' spheres onto that disk,
///   one disk chosen in proportion to its area A_j, so pdf_pos = #{j : o ∈ disk_j}/Σ A_j.
/// * Constant and environment lights are not projected (they emit as for the global map).
///
/// Lights are chosen for the caustic stream in proportion to power among those that see a
/// target (environments always); a light that sees none sends no caustic photons.
#[derive(Clone, Debug)]
pub struct ProjectionMap {
    targets: Vec<Target>,
    pub(super) lights: Distribution1D,
}

impl ProjectionMap {
    /// Targets: the bounding spheres of the shapes whose BSDF [`is_specular`] (not `null`
    /// shapes: light passes them unchanged, they focus nothing).
    pub fn new(scene: &Scene, specular_threshold: f32) -> ProjectionMap {
        let targets: Vec<Target> = scene
            .shapes
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                scene
                    .bsdfs
                    .get(s.bsdf as usize)
                    .is_some_and(|b| !matches!(b, Bsdf::Null(_)) && is_specular(b, specular_threshold))
            })
            .filter_map(|(i, s)| {
                // A sphere is its own bounding sphere (its box's would be √3 times larger and
                // waste 2/3 of the photons); other shapes use their box's bounding sphere.
                let (center, radius) = match &s.geometry {
                    Geometry::Sphere(sphere) => (sphere.center, sphere.radius),
                    _ => s.bounds().bounding_sphere(),
                };
                (center.is_finite() && radius.is_finite() && radius > 0.0).then_some(Target {
                    center,
                    radius,
                    shape: i as u32,
                })
            })
            .collect();
        let mut map = ProjectionMap { targets, lights: Distribution1D::new(&[]) };
        let weights: Vec<f32> = scene
            .lights
            .iter()
            .map(|l| if map.sees_target(l) { l.power(&scene.shapes).average() } else { 0.0 })
            .collect();
        map.lights = Distribution1D::new(&weights);
        map
    }

    /// True when some light sends projected (or, for environments, unprojected) caustic photons.
    pub fn is_empty(&self) -> bool {
        !(self.lights.integral() > 0.0)
    }

    /// Number of specular targets.
    pub fn target_count(&self) -> usize {
        self.targets.len()
    }

    /// Whether `light` can send a photon into some target (a cheap, conservative test).
    fn sees_target(&self, light: &Light) -> bool {
        match light {
            Light::Constant(_) | Light::Envmap(_) => true,
            Light::Directional(_) => !self.targets.is_empty(),
            Light::Area(l) => self.targets.iter().any(|t| t.shape != l.shape),
            Light::Point(l) => {
                let e = EmissionPoint { p: l.position, n: None, own_shape: None, spot: None };
                self.targets.iter().any(|t| e.weight(t, &Cone::towards(e.p, t)) > 0.0)
            }
            Light::Spot(l) => {
                let e =
                    EmissionPoint { p: l.position, n: None, own_shape: None, spot: Some((l.frame.n, l.cutoff_angle)) };
                self.targets.iter().any(|t| e.weight(t, &Cone::towards(e.p, t)) > 0.0)
            }
            Light::Projector(l) => {
                let e = EmissionPoint { p: l.position, n: None, own_shape: None, spot: None };
                self.targets.iter().any(|t| e.weight(t, &Cone::towards(e.p, t)) > 0.0)
            }
        }
    }

    /// Sum W of the cone weights seen from `e`.
    fn total_weight(&self, e: &EmissionPoint) -> f32 {
        self.targets.iter().map(|t| e.weight(t, &Cone::towards(e.p, t))).sum()
    }

    /// Samples a direction from the cone mixture at `e`: (direction, solid-angle pdf).
    fn sample_direction(&self, e: &EmissionPoint, u_sel: f32, u_dir: Vec2) -> Option<(Vec3, f32)> {
        let total = self.total_weight(e);
        if !(total > 0.0) {
            return None;
        }
        let mut pick = u_sel * total;
        let mut chosen = None;
        for (j, t) in self.targets.iter().enumerate() {
            let cone = Cone::towards(e.p, t);
            let w = e.weight(t, &cone);
            if w > 0.0 {
                chosen = Some((j, cone));
                if pick < w {
                    break;
                }
                pick -= w;
            }
        }
        let (j, cone) = chosen?;
        let d = cone.sample(u_dir);
        let pdf = self.pdf_direction_counting(e, total, d, Some(j));
        Some((d, pdf))
    }

    /// #{j : d ∈ cone_j}/W; the cone `always` (the one sampled from) counts even where
    /// rounding puts `d` just outside it.
    fn pdf_direction_counting(&self, e: &EmissionPoint, total: f32, d: Vec3, always: Option<usize>) -> f32 {
        let mut count = 0u32;
        for (j, t) in self.targets.iter().enumerate() {
            let cone = Cone::towards(e.p, t);
            if e.weight(t, &cone) > 0.0 && (always == Some(j) || cone.contains(d)) {
                count += 1;
            }
        }
        count as f32 / total
    }

    /// Solid-angle density of the direction mixture at `e` (0 when no cone contains `d`).
    #[cfg(test)]
    fn pdf_direction(&self, e: &EmissionPoint, d: Vec3) -> f32 {
        let total = self.total_weight(e);
        if !(total > 0.0) {
            return 0.0;
        }
        self.pdf_direction_counting(e, total, d, None)
    }

    /// The targets' disks on the emission disk of a directional light travelling along `d`:
    /// (2D centre, radius) in the frame of `d`.
    #[inline]
    fn disk(frame: &Frame, center: Vec3, t: &Target) -> (Vec2, f32) {
        let c = t.center - center;
        (Vec2::new(c.dot(frame.s), c.dot(frame.t)), t.radius)
    }

    /// Samples a projected emission ray of light `light_index`: (ray, Φ₀ before light selection,
    /// i.e. Le·|cos|/(pdf_pos·pdf_dir), and the densities for photon differentials). `None` is a
    /// path of zero flux.
    pub(super) fn sample_emission(
        &self,
        scene: &Scene,
        light: &Light,
        u_pos: Vec2,
        u_sel: f32,
        u_dir: Vec2,
    ) -> Option<(Ray, Color, EmissionSpread)> {
        match light {
            Light::Point(l) => {
                let e = EmissionPoint { p: l.position, n: None, own_shape: None, spot: None };
                let (d, pdf) = self.sample_direction(&e, u_sel, u_dir)?;
                Some((Ray::new(l.position, d), l.intensity / pdf, point_spread(pdf)))
            }
            Light::Spot(l) => {
                let e =
                    EmissionPoint { p: l.position, n: None, own_shape: None, spot: Some((l.frame.n, l.cutoff_angle)) };
                let (d, pdf) = self.sample_direction(&e, u_sel, u_dir)?;
                if !(l.falloff(l.frame.to_local(d)) > 0.0) {
                    return None;
                }
                Some((Ray::new(l.position, d), l.emitted(d, pdf), point_spread(pdf)))
            }
            Light::Projector(l) => {
                // The cones towards the targets cover them; the frustum only zeroes intensity.
                let e = EmissionPoint { p: l.position, n: None, own_shape: None, spot: None };
                let (d, pdf) = self.sample_direction(&e, u_sel, u_dir)?;
                let intensity = l.intensity_towards(d);
                if intensity.is_black() {
                    return None;
                }
                Some((Ray::new(l.position, d), intensity / pdf, point_spread(pdf)))
            }
            Light::Area(l) => {
                let shape = scene.shapes.get(l.shape as usize)?;
                let ps = shape.sample_position(u_pos);
                if !(ps.pdf > 0.0) {
                    return None;
                }
                let e = EmissionPoint { p: ps.p, n: Some(ps.n), own_shape: Some(l.shape), spot: None };
                let (d, pdf) = self.sample_direction(&e, u_sel, u_dir)?;
                let cos = d.dot(ps.n);
                if !(cos > 0.0) {
                    return None; // back side of a one-sided emitter: weight 0
                }
                let o = crate::geometry::offset_ray_origin(ps.p, ps.n, d);
                let spread = EmissionSpread { n: ps.n, pdf_pos: Some(ps.pdf), pdf_dir: Some(pdf) };
                Some((Ray::new(o, d), l.radiance.eval(ps.tex_point(l.shape)) * (cos / (ps.pdf * pdf)), spread))
            }
            Light::Directional(l) => {
                let d = l.direction;
                let frame = Frame::from_normal(d);
                let area = |t: &Target| PI * t.radius * t.radius;
                let total: f32 = self.targets.iter().map(area).sum();
                if !(total > 0.0) {
                    return None;
                }
                let mut pick = u_sel * total;
                let mut chosen = 0;
                for (j, t) in self.targets.iter().enumerate() {
                    chosen = j;
                    if pick < area(t) {
                        break;
                    }
                    pick -= area(t);
                }
                let (c, r) = Self::disk(&frame, l.scene_center, &self.targets[chosen]);
                let x = c + warp::square_to_uniform_disk_concentric(u_pos) * r;
                let count = self
                    .targets
                    .iter()
                    .enumerate()
                    .filter(|&(j, t)| {
                        let (cj, rj) = Self::disk(&frame, l.scene_center, t);
                        j == chosen || (x - cj).length_squared() <= rj * rj
                    })
                    .count();
                let pdf_pos = count as f32 / total;
                // Same plane as the unprojected origin (light::infinite_emission_origin).
                let o = l.scene_center - d * l.scene_radius + frame.s * x.x + frame.t * x.y;
                let spread = EmissionSpread { n: d, pdf_pos: Some(pdf_pos), pdf_dir: None };
                Some((Ray::new(o, d), l.irradiance / pdf_pos, spread))
            }
            Light::Constant(_) | Light::Envmap(_) => {
                let es = light.sample_emission(&scene.shapes, u_pos, u_dir)?;
                let spread = EmissionSpread {
                    n: es.n,
                    pdf_pos: (!es.delta_pos).then_some(es.pdf_pos),
                    pdf_dir: (!es.delta_dir).then_some(es.pdf_dir),
                };
                Some((es.ray, es.weight, spread))
            }
        }
    }
}

/// A light with one position: only the direction spreads.
fn point_spread(pdf_dir: f32) -> EmissionSpread {
    EmissionSpread { n: Vec3::ZERO, pdf_pos: None, pdf_dir: Some(pdf_dir) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    /// Three targets seen from the origin: two whose cones overlap, one behind the xy-plane.
    fn targets() -> ProjectionMap {
        let t = |x: f32, y: f32, z: f32, radius: f32, shape: u32| Target { center: Vec3::new(x, y, z), radius, shape };
        ProjectionMap {
            targets: vec![t(2.0, 0.0, 0.5, 1.0, 0), t(1.6, 1.0, 0.8, 0.7, 1), t(0.0, 0.5, -3.0, 1.5, 2)],
            lights: Distribution1D::new(&[1.0]),
        }
    }

    /// Checks the mixture density two ways with N uniform and N mixture samples:
    /// ∫ pdf dω = 1, and E_mixture[g/pdf] = ∫ over the cones' union of g (importance sampling
    /// identity; fails if overlaps are not counted or a cone is sampled in the wrong proportion).
    fn check_mixture(map: &ProjectionMap, e: &EmissionPoint) {
        let n = 200_000;
        let g = |d: Vec3| 1.0 + 0.9 * d.y;
        let mut rng = Sampler::new(1, 2, 3, 4);
        let (mut pdf_sum, mut union_g, mut union_g2) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..n {
            let d = warp::square_to_uniform_sphere(rng.next_2d());
            let pdf = map.pdf_direction(e, d) as f64;
            pdf_sum += pdf;
            if pdf > 0.0 {
                let v = g(d) as f64 * 4.0 * PI as f64;
                union_g += v;
                union_g2 += v * v;
            }
        }
        let integral = pdf_sum * 4.0 * PI as f64 / n as f64;
        assert!((integral - 1.0).abs() < 0.02, "∫ pdf dω = {integral}");
        let (mut est, mut est2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let (d, pdf) = map.sample_direction(e, rng.next_1d(), rng.next_2d()).expect("a direction");
            assert!(pdf > 0.0 && (pdf - map.pdf_direction(e, d)).abs() <= 1e-3 * pdf);
            let v = (g(d) / pdf) as f64;
            est += v;
            est2 += v * v;
        }
        let (m1, m2) = (union_g / n as f64, est / n as f64);
        let var = (union_g2 / n as f64 - m1 * m1 + est2 / n as f64 - m2 * m2) / n as f64;
        assert!((m1 - m2).abs() < 4.5 * var.sqrt(), "∫ g over the union {m1} vs E[g/pdf] {m2} (σ {})", var.sqrt());
    }

    #[test]
    fn cone_mixture_density_counts_overlaps() {
        let map = targets();
        // A point light sees all three cones.
        check_mixture(&map, &EmissionPoint { p: Vec3::ZERO, n: None, own_shape: None, spot: None });
        // A one-sided emitter facing +z: the third target lies behind it and is skipped, and
        // the first target is the emitter itself.
        let e = EmissionPoint { p: Vec3::ZERO, n: Some(Vec3::Z), own_shape: Some(0), spot: None };
        assert_eq!(e.weight(&map.targets[2], &Cone::towards(e.p, &map.targets[2])), 0.0);
        assert_eq!(e.weight(&map.targets[0], &Cone::towards(e.p, &map.targets[0])), 0.0);
        check_mixture(&map, &e);
        // Inside a bounding sphere every direction is a candidate.
        check_mixture(&map, &EmissionPoint { p: Vec3::new(1.8, 0.2, 0.5), n: None, own_shape: None, spot: None });
    }

    #[test]
    fn spot_skips_targets_outside_its_beam() {
        let map = targets();
        // Beam along −z with a 30° cutoff: only the third target's cone meets it.
        let e = EmissionPoint { p: Vec3::ZERO, n: None, own_shape: None, spot: Some((-Vec3::Z, 30f32.to_radians())) };
        let w: Vec<f32> = map.targets.iter().map(|t| e.weight(t, &Cone::towards(e.p, t))).collect();
        assert!(w[0] == 0.0 && w[1] == 0.0 && w[2] > 0.0, "{w:?}");
    }
}
