//! Photon differentials (Schjøth, Frisvad, Erleben & Sporring 2007, "Photon differentials",
//! GRAPHITE): each caustic photon carries ray differentials (Igehy 1999) with respect to its
//! emission parameters, transported through the specular chain, and is stored with the
//! anisotropic elliptical footprint they span on the receiving surface; the radiance estimate
//! then gives every photon its own kernel over that ellipse instead of one k-nearest disc.
//!
//! **Initial differentials** ([`PhotonDifferential::from_emission`]). A photon path is one
//! Monte Carlo sample of the light's emitted rays: N photons with origin density p_A (area
//! measure) and direction density p_ω (solid angle) each stand for an area 1/(N p_A) of the
//! light's surface and a solid angle 1/(N p_ω) of its directions. The photon carries two
//! differentials of two parameters each:
//! * *positional* (lights with extent: area lights, directional lights' disk): the origin moves
//!   over the disc of area 1/(N p_A) in the tangent plane of the emission point, radius
//!   r_A = 1/√(π N p_A), direction fixed (do/dx = r_A s, do/dy = r_A t);
//! * *directional* (lights with a spread of directions: area lights' cosine lobe, point and spot
//!   lights' cones, projected emission's cone mixture): the direction moves over the disc of
//!   solid angle 1/(N p_ω) around it, radius r_ω = 1/√(π N p_ω), origin fixed.
//!
//! N is only known once a map has filled, so the tracer transports the shares of N = 1 and the
//! stored footprints are scaled by 1/√N at the end (every operation below is linear in the
//! derivatives).
//!
//! **Transport.** At every hit the differentials are transferred to the surface's tangent
//! plane along the ray (Igehy eqs. 2–5), and at a specular vertex reflected or refracted (Igehy
//! eqs. 10–16; [`crate::geometry::differential`]), with the normal's derivatives from the
//! surface's curvature: exact for spheres and for meshes with vertex normals; flat faces,
//! disks, rectangles and cylinders are treated as flat (zero normal derivative — exact for the
//! planar ones, an approximation for the cylinder's curved side). This is the same rule set as
//! the camera paths' footprints (`progressive::footprint::{surface_frame, scatter}`, reused
//! here): rough surfaces followed as specular (roughness below `specular_threshold`) scatter
//! the differential about the half vector of the sampled directions.
//!
//! **Diffuse and glossy bounces** do not occur before storage: the caustic map holds LS+D
//! photons, stored at the first non-specular hit, so no widening rule is needed (the global
//! map, whose photons follow diffuse bounces, keeps the k-nearest estimate).
//!
//! **Footprint at storage** ([`Ellipse`]). With the four position derivatives v₁…v₄ (two
//! positional, two directional) projected onto the tangent plane along the incoming direction,
//! the photon's share — a unit 4-ball of its emission parameters — maps to the ellipse
//! {x : xᵀ Σ⁻¹ x ≤ 1} with Σ = Σᵢ vᵢ vᵢᵀ (the image of a ball under a linear map J is the
//! ellipse of J Jᵀ): its semi-axes are the square roots of Σ's eigenvalues. A photon focused
//! to a point by a lens gets a needle or a dot, one spread by a convex mirror a wide disc. This
//! is Schjøth et al.'s footprint, with the positional and directional spreads combined in
//! quadrature instead of choosing one per light type.
//!
//! **Kernel** ([`FootprintPhoton::kernel`]). Epanechnikov over the ellipse, normalised to
//! integrate to one over the tangent plane: K(x) = 2/(π a b) · (1 − u² − v²) with u, v the
//! offsets along the axes in units of the semi-axes a ≥ b (∫ over the unit disc of (1 − r²) is
//! π/2). The irradiance estimate is E(x) = Σ Φᵢ Kᵢ(x) over the photons whose footprint covers x
//! (Schjøth et al. eq. 9 with their kernel replaced by this one): each photon's flux is spread
//! over exactly its own footprint, so the estimate conserves the map's flux on planar receivers.
//!
//! **Storage.** [`FootprintPhoton`]: the 24-byte [`Photon`] plus the ellipse's major axis
//! (octahedral, 2 bytes), 2 bytes of padding and its semi-axes (2 × f32): 36 bytes; the
//! [`crate::spatial::footprint_bvh`] over them adds ~16 bytes per photon.

use super::record::{decode_octahedral, encode_octahedral};
use super::Photon;
use crate::bsdf::Bsdf;
use crate::geometry::differential::RayDifferential;
use crate::geometry::SurfaceInteraction;
use crate::math::{Frame, PI};
use crate::shape::Shape;
use crate::spatial::footprint_bvh::Footprint;
use crate::transport::differential::{scatter, surface_frame};
use glam::Vec3;

/// How an emitted ray was sampled: what its share of the light's rays is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmissionSpread {
    /// Normal at the origin (area lights; the direction of travel for lights at infinity).
    pub n: Vec3,
    /// Density of the origin in area measure; `None` for a delta position (point, spot).
    pub pdf_pos: Option<f32>,
    /// Density of the direction in solid angle; `None` for a delta direction (directional).
    pub pdf_dir: Option<f32>,
}

/// A photon's two ray differentials (module documentation): `position` varies the origin over
/// its share of the light's area, `direction` the direction over its share of solid angle.
/// Both describe the same ray (same `o` and `d`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhotonDifferential {
    pub position: RayDifferential,
    pub direction: RayDifferential,
}

/// Radius of the disc of measure 1/pdf (the share of one of N = 1 samples).
#[inline]
fn share_radius(pdf: Option<f32>) -> Option<f32> {
    let pdf = pdf?;
    let r = (1.0 / (PI * pdf)).sqrt();
    (pdf > 0.0 && r.is_finite()).then_some(r)
}

impl PhotonDifferential {
    /// The differentials of a photon leaving a light along (o, d) (module documentation;
    /// shares of N = 1 emitted photons).
    pub fn from_emission(o: Vec3, d: Vec3, spread: &EmissionSpread) -> PhotonDifferential {
        let mut position = RayDifferential::new(o, d);
        let mut direction = RayDifferential::new(o, d);
        if let Some(r) = share_radius(spread.pdf_pos) {
            let f = Frame::from_normal(if spread.n.length_squared() > 0.0 { spread.n } else { d });
            position.do_dx = f.s * r;
            position.do_dy = f.t * r;
        }
        if let Some(r) = share_radius(spread.pdf_dir) {
            let f = Frame::from_normal(d);
            direction.dd_dx = f.s * r;
            direction.dd_dy = f.t * r;
        }
        PhotonDifferential { position, direction }
    }

    /// The ray's origin and direction.
    pub fn ray(&self) -> (Vec3, Vec3) {
        (self.position.o, self.position.d)
    }

    /// Moves both differentials to the hit `p` on the plane with normal `n` (Igehy eqs. 2–5).
    pub fn transfer(&mut self, p: Vec3, n: Vec3) {
        let t = (p - self.position.o).dot(self.position.d);
        self.position = self.position.transfer(t, n);
        self.direction = self.direction.transfer(t, n);
        // The hit as found by the tracer (the transfer's o + t d differs by rounding only).
        self.position.o = p;
        self.direction.o = p;
    }

    /// The specular scattering at `si` (the differentials transferred there) on `shape` with
    /// `bsdf` that sent the photon on along `d_out`: Igehy's reflection or refraction with the
    /// surface's normal derivatives (module documentation).
    pub fn scatter(&mut self, shape: &Shape, si: &SurfaceInteraction, bsdf: &Bsdf, d_out: Vec3) {
        let fp = surface_frame(shape, si, self.position.do_dx, self.position.do_dy);
        let fd = surface_frame(shape, si, self.direction.do_dx, self.direction.do_dy);
        self.position = scatter(&self.position, &fp, bsdf, si, d_out);
        self.direction = scatter(&self.direction, &fd, bsdf, si, d_out);
    }

    /// The footprint ellipse in the plane with normal `n` through the current origin (the
    /// differentials transferred there): `None` when it is not finite.
    pub fn footprint(&self, n: Vec3) -> Option<Ellipse> {
        Ellipse::spanned(n, &[self.position.do_dx, self.position.do_dy, self.direction.do_dx, self.direction.do_dy])
    }

    /// The footprint's semi-axes after a further free flight `t` on the plane perpendicular to
    /// the ray (where a focused photon converges).
    pub fn semi_axes_at(&self, t: f32) -> Option<(f32, f32)> {
        let (a, b) = self.position.position_derivatives_at(t);
        let (c, d) = self.direction.position_derivatives_at(t);
        Ellipse::spanned(self.position.d, &[a, b, c, d]).map(|e| (e.a, e.b))
    }
}

/// An ellipse in a plane: unit major axis, semi-axes a ≥ b ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    pub major: Vec3,
    pub a: f32,
    pub b: f32,
}

impl Ellipse {
    /// The image of the unit ball under the vectors `v` (module documentation: Σ = Σ vᵢ vᵢᵀ
    /// in the plane with normal `n`).
    pub fn spanned(n: Vec3, v: &[Vec3]) -> Option<Ellipse> {
        let f = Frame::from_normal(n);
        let (mut sxx, mut sxy, mut syy) = (0.0f64, 0.0f64, 0.0f64);
        for v in v {
            let (x, y) = (v.dot(f.s) as f64, v.dot(f.t) as f64);
            sxx += x * x;
            sxy += x * y;
            syy += y * y;
        }
        let half_tr = 0.5 * (sxx + syy);
        let disc = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
        let (l1, l2) = (half_tr + disc, (half_tr - disc).max(0.0));
        let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let major = f.s * theta.cos() as f32 + f.t * theta.sin() as f32;
        let e = Ellipse { major, a: l1.sqrt() as f32, b: l2.sqrt() as f32 };
        (e.a.is_finite() && e.b.is_finite() && major.is_finite()).then_some(e)
    }
}

/// A caustic photon with its elliptical footprint (module documentation, 36 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootprintPhoton {
    pub photon: Photon,
    major: u16,
    _pad: u16,
    semi_axes: [f32; 2],
}

/// Size of [`FootprintPhoton`] in bytes.
pub const FOOTPRINT_PHOTON_BYTES: usize = std::mem::size_of::<FootprintPhoton>();

impl FootprintPhoton {
    /// `photon` with footprint `e` (its major axis is made perpendicular to the photon's
    /// normal when decoded).
    pub fn new(photon: Photon, e: &Ellipse) -> FootprintPhoton {
        FootprintPhoton { photon, major: encode_octahedral(e.major), _pad: 0, semi_axes: [e.a, e.b] }
    }

    /// The semi-axes (a ≥ b).
    #[inline]
    pub fn semi_axes(&self) -> (f32, f32) {
        (self.semi_axes[0], self.semi_axes[1])
    }

    /// Scales the footprint by `s`, then bounds its semi-axes to [lo, hi] (a ≥ b kept).
    pub fn scale_and_bound(&mut self, s: f32, lo: f32, hi: f32) {
        let a = (self.semi_axes[0] * s).clamp(lo, hi);
        let b = (self.semi_axes[1] * s).clamp(lo, hi).min(a);
        self.semi_axes = if a.is_finite() && b.is_finite() { [a, b] } else { [hi, hi] };
    }

    /// The footprint's axes: unit major and minor axis in the photon's tangent plane.
    #[inline]
    pub fn axes(&self) -> (Vec3, Vec3) {
        self.axes_with(self.photon.normal())
    }

    /// [`FootprintPhoton::axes`] with the photon's normal `n` (`self.photon.normal()`) already
    /// decoded.
    #[inline]
    fn axes_with(&self, n: Vec3) -> (Vec3, Vec3) {
        let m = decode_octahedral(self.major);
        let major = (m - n * m.dot(n)).normalize_or_zero();
        let major = if major == Vec3::ZERO { Frame::from_normal(n).s } else { major };
        (major, n.cross(major))
    }

    /// The photon's kernel at `x` (module documentation): Epanechnikov over the ellipse,
    /// ∫ K dA = 1 over the tangent plane; 0 outside the ellipse or farther than a from the plane.
    #[inline]
    pub fn kernel(&self, x: Vec3) -> f32 {
        self.kernel_with(x, self.photon.normal())
    }

    /// [`FootprintPhoton::kernel`] with the photon's normal `n` (`self.photon.normal()`)
    /// already decoded, as an estimate that also tests it has it: the same value, one decode
    /// instead of three.
    #[inline]
    pub fn kernel_with(&self, x: Vec3, n: Vec3) -> f32 {
        let (a, b) = self.semi_axes();
        if !(b > 0.0) {
            return 0.0;
        }
        let v = x - self.photon.position;
        if v.dot(n).abs() > a {
            return 0.0;
        }
        let (major, minor) = self.axes_with(n);
        let (u, w) = (v.dot(major) / a, v.dot(minor) / b);
        let r2 = u * u + w * w;
        if r2 >= 1.0 {
            0.0
        } else {
            2.0 / (PI * a * b) * (1.0 - r2)
        }
    }
}

impl Footprint for FootprintPhoton {
    #[inline(always)]
    fn center(&self) -> Vec3 {
        self.photon.position
    }
    #[inline(always)]
    fn radius(&self) -> f32 {
        self.semi_axes[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Color, Sampler};

    /// ∫ K dA = 1 over the plane for ellipses of any shape and orientation (Monte Carlo over
    /// the bounding square, 4σ).
    #[test]
    fn elliptical_kernel_integrates_to_one() {
        let mut rng = Sampler::new(9, 0, 0, 0);
        for (k, (a, b)) in [(0.3f32, 0.3f32), (0.5, 0.05), (0.02, 0.019), (1.0, 0.001)].into_iter().enumerate() {
            let n = Vec3::new(0.3, 1.0, -0.2 * k as f32).normalize();
            let f = Frame::from_normal(n);
            let ang = 0.7 * k as f32;
            let major = f.s * ang.cos() + f.t * ang.sin();
            let p = Vec3::new(1.0, -2.0, 0.5);
            let photon = Photon::new(p, n, n, Color::WHITE, 1);
            let fp = FootprintPhoton::new(photon, &Ellipse { major, a, b });
            // Sample the ellipse's bounding box in its own frame (importance: the box's area).
            let (ma, mi) = fp.axes();
            let m = 400_000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..m {
                let (u, v) = (2.0 * rng.next_1d() - 1.0, 2.0 * rng.next_1d() - 1.0);
                let x = p + ma * (u * a) + mi * (v * b);
                let y = (fp.kernel(x) * 4.0 * a * b) as f64;
                sum += y;
                sum2 += y * y;
            }
            let mean = sum / m as f64;
            let sigma = ((sum2 / m as f64 - mean * mean) / m as f64).sqrt();
            assert!((mean - 1.0).abs() < 4.0 * sigma + 1e-3, "a {a} b {b}: ∫K = {mean} ± {sigma}");
            // Outside the ellipse and off the plane: zero.
            assert_eq!(fp.kernel(p + ma * (1.01 * a)), 0.0);
            assert_eq!(fp.kernel(p + n * (1.01 * a)), 0.0);
        }
    }

    #[test]
    fn ellipse_of_spanning_vectors() {
        // Σ = diag(4, 1) in the plane z = 0 rotated by 30°: semi-axes 2 and 1.
        let ang = 30f32.to_radians();
        let (e1, e2) = (Vec3::new(ang.cos(), ang.sin(), 0.0), Vec3::new(-ang.sin(), ang.cos(), 0.0));
        let e = Ellipse::spanned(Vec3::Z, &[e1 * 2.0, e2, Vec3::ZERO, Vec3::ZERO]).unwrap();
        assert!((e.a - 2.0).abs() < 1e-5 && (e.b - 1.0).abs() < 1e-5, "{e:?}");
        assert!(e.major.dot(e1).abs() > 0.9999, "{e:?}");
        // Two equal vectors: a needle (b = 0); the sum of independent spreads in quadrature.
        let e = Ellipse::spanned(Vec3::Z, &[e1, e1, Vec3::ZERO, e1 * 2.0]).unwrap();
        assert!((e.a - 6f32.sqrt()).abs() < 1e-5 && e.b < 1e-3, "{e:?}");
    }

    #[test]
    fn record_is_compact_and_bounds_hold() {
        assert_eq!(FOOTPRINT_PHOTON_BYTES, 36);
        let p = Photon::new(Vec3::ZERO, Vec3::Z, Vec3::Z, Color::WHITE, 1);
        let mut fp = FootprintPhoton::new(p, &Ellipse { major: Vec3::X, a: 1.0, b: 1e-6 });
        fp.scale_and_bound(0.5, 1e-3, 0.2);
        assert_eq!(fp.semi_axes(), (0.2, 1e-3));
        fp.scale_and_bound(f32::NAN, 1e-3, 0.2);
        assert_eq!(fp.semi_axes(), (0.2, 0.2));
    }
}
