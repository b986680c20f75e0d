//! BSDFs: a closed enum with static dispatch. Conventions follow Mitsuba 3:
//! * directions are unit vectors pointing away from the surface; `si.wi` (local, shading frame)
//!   points towards where the path came from, `wo` is the other direction;
//! * `eval` returns f(wi, wo)·|cos θo| (the cosine foreshortening is included);
//! * `sample` returns the direction, its pdf (solid angle) and the weight f·|cos θo| / pdf;
//! * delta lobes have `eval == 0` and `pdf == 0`; their sample has `pdf == 1` by convention and
//!   `flags` containing a DELTA bit.
//!
//! * [`BsdfSample::eta`] is η_t/η_i of a sampled refraction (int_ior/ext_ior when entering from
//!   outside), 1 otherwise; `mask`'s pass-through is flagged `NULL | DELTA_TRANSMISSION` and is
//!   not a scattering event.
//!
//! [`TransportMode::Radiance`] is used for camera paths, [`TransportMode::Importance`] for light
//! paths and photons. Refraction scales radiance by (η_i/η_t)² but not importance (Veach 1997,
//! §5.2): a radiance path entering glass is weighted by 1/η², so radiance inside is η² times
//! the radiance outside. The shading-normal correction (Veach 1997, §5.3) is applied here,
//! once, for all BSDFs: see [`Bsdf::eval`], [`Bsdf::sample`].
//!
//! Each variant lives in its own file with a Mitsuba-style parameter table; formulas follow
//! Mitsuba 3 (checked value by value against Mitsuba 3.9.1 in `mitsuba_reference.rs`). The
//! variants work in the local shading frame (`eval`, `pdf`, `sample` with local directions);
//! the adapters (`twosided`, `mask`, `normalmap`, `blendbsdf`) call their nested BSDF's local functions.

pub mod blend_bsdf;
pub mod bump_map;
pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod mask;
pub mod microfacet;
#[cfg(test)]
mod mitsuba_reference;
pub mod normal_map;
pub mod null;
pub mod phong;
pub mod plastic;
pub mod principled;
pub mod principled_helpers;
pub mod principled_thin;
pub mod rough_conductor;
pub mod rough_dielectric;
pub mod rough_plastic;
pub mod thin_dielectric;
pub mod two_sided;

pub use blend_bsdf::BlendBsdf;
pub use bump_map::BumpMap;
pub use conductor::{named_conductor, Conductor};
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use mask::Mask;
pub use microfacet::MicrofacetType;
pub use normal_map::NormalMap;
pub use null::Null;
pub use phong::Phong;
pub use plastic::Plastic;
pub use principled::{Principled, PrincipledIor};
pub use principled_thin::PrincipledThin;
pub use rough_conductor::RoughConductor;
pub use rough_dielectric::RoughDielectric;
pub use rough_plastic::RoughPlastic;
pub use thin_dielectric::ThinDielectric;
pub use two_sided::TwoSided;

use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use glam::{Vec2, Vec3};

/// Which quantity a path carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    /// Camera paths carry radiance.
    Radiance,
    /// Light paths and photons carry importance / flux.
    Importance,
}

/// Lobe flags (a tiny bit set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BsdfFlags(pub u32);

impl BsdfFlags {
    pub const NONE: BsdfFlags = BsdfFlags(0);
    pub const DIFFUSE_REFLECTION: BsdfFlags = BsdfFlags(1);
    pub const DIFFUSE_TRANSMISSION: BsdfFlags = BsdfFlags(2);
    pub const GLOSSY_REFLECTION: BsdfFlags = BsdfFlags(4);
    pub const GLOSSY_TRANSMISSION: BsdfFlags = BsdfFlags(8);
    pub const DELTA_REFLECTION: BsdfFlags = BsdfFlags(16);
    pub const DELTA_TRANSMISSION: BsdfFlags = BsdfFlags(32);
    /// Straight pass-through (e.g. the transparent part of `mask`): not a scattering event.
    pub const NULL: BsdfFlags = BsdfFlags(64);

    pub const DIFFUSE: BsdfFlags = BsdfFlags(1 | 2);
    pub const GLOSSY: BsdfFlags = BsdfFlags(4 | 8);
    pub const SMOOTH: BsdfFlags = BsdfFlags(1 | 2 | 4 | 8);
    pub const DELTA: BsdfFlags = BsdfFlags(16 | 32 | 64);
    pub const REFLECTION: BsdfFlags = BsdfFlags(1 | 4 | 16);
    pub const TRANSMISSION: BsdfFlags = BsdfFlags(2 | 8 | 32 | 64);

    #[inline]
    pub fn contains(self, o: BsdfFlags) -> bool {
        self.0 & o.0 == o.0
    }
    #[inline]
    pub fn intersects(self, o: BsdfFlags) -> bool {
        self.0 & o.0 != 0
    }
    /// True when the BSDF (or sampled lobe) has a non-delta component that NEE can evaluate.
    #[inline]
    pub fn has_smooth(self) -> bool {
        self.intersects(BsdfFlags::SMOOTH)
    }
    #[inline]
    pub fn is_delta(self) -> bool {
        self.intersects(BsdfFlags::DELTA) && !self.has_smooth()
    }
}

impl std::ops::BitOr for BsdfFlags {
    type Output = BsdfFlags;
    fn bitor(self, o: BsdfFlags) -> BsdfFlags {
        BsdfFlags(self.0 | o.0)
    }
}

/// Result of [`Bsdf::sample`].
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Sampled direction in world space.
    pub wo: Vec3,
    /// Solid-angle pdf (1 for delta lobes by convention).
    pub pdf: f32,
    /// f·|cos θo|/pdf, with the transport-mode factors and shading-normal correction applied.
    pub weight: Color,
    /// Relative index of refraction η_o/η_i of a transmission (1 for reflection).
    pub eta: f32,
    /// The lobe that was sampled.
    pub flags: BsdfFlags,
}

/// Per-variant BSDF models work in the local shading frame and implement this contract.
/// `wi` and `wo` are local; `eval` includes |cos θo|; `sample` returns (local wo, pdf, weight,
/// eta, flags). The wrapper [`Bsdf`] handles world space, transport mode corrections common to
/// all models, and the shading-normal correction.
#[derive(Clone, Copy, Debug)]
pub struct LocalSample {
    pub wo: Vec3,
    pub pdf: f32,
    pub weight: Color,
    pub eta: f32,
    pub flags: BsdfFlags,
}

#[derive(Clone, Debug)]
pub enum Bsdf {
    Diffuse(Diffuse),
    Dielectric(Dielectric),
    ThinDielectric(ThinDielectric),
    Conductor(Conductor),
    RoughConductor(RoughConductor),
    RoughDielectric(RoughDielectric),
    Plastic(Plastic),
    RoughPlastic(RoughPlastic),
    Phong(Phong),
    TwoSided(TwoSided),
    Mask(Mask),
    NormalMap(NormalMap),
    BumpMap(BumpMap),
    Principled(Principled),
    PrincipledThin(PrincipledThin),
    BlendBsdf(BlendBsdf),
    Null(Null),
}

/// Static dispatch over every variant.
macro_rules! dispatch {
    ($self:expr, $b:ident => $e:expr) => {
        match $self {
            Bsdf::Diffuse($b) => $e,
            Bsdf::Dielectric($b) => $e,
            Bsdf::ThinDielectric($b) => $e,
            Bsdf::Conductor($b) => $e,
            Bsdf::RoughConductor($b) => $e,
            Bsdf::RoughDielectric($b) => $e,
            Bsdf::Plastic($b) => $e,
            Bsdf::RoughPlastic($b) => $e,
            Bsdf::Phong($b) => $e,
            Bsdf::TwoSided($b) => $e,
            Bsdf::Mask($b) => $e,
            Bsdf::NormalMap($b) => $e,
            Bsdf::BumpMap($b) => $e,
            Bsdf::Principled($b) => $e,
            Bsdf::PrincipledThin($b) => $e,
            Bsdf::BlendBsdf($b) => $e,
            Bsdf::Null($b) => $e,
        }
    };
}

impl Bsdf {
    /// Whether evaluating or sampling this BSDF reads the hit's uv (a texture that is not a
    /// constant): where not, [`crate::scene::Scene::new`] lets spheres skip computing it.
    /// Conservative: every BSDF not listed here answers yes.
    pub fn reads_uv(&self) -> bool {
        match self {
            Bsdf::Null(_) => false,
            Bsdf::Diffuse(d) => d.reflectance.reads_uv(),
            Bsdf::Dielectric(d) => d.specular_reflectance.reads_uv() || d.specular_transmittance.reads_uv(),
            Bsdf::ThinDielectric(d) => d.specular_reflectance.reads_uv() || d.specular_transmittance.reads_uv(),
            Bsdf::Conductor(c) => c.specular_reflectance.reads_uv(),
            Bsdf::TwoSided(t) => t.front.reads_uv() || t.back.reads_uv(),
            _ => true,
        }
    }

    /// What a shadow ray keeps passing straight through this surface (Mitsuba 3's
    /// `eval_null_transmission`, which its volpath's shadow rays multiply in): 1 for `null`,
    /// 1 − opacity for `mask`, (1 − R')·specular_transmittance for `thindielectric`; `None`
    /// for every other BSDF (the surface blocks). Used by the medium-aware visibility only.
    #[inline]
    pub fn null_transmission(&self, si: &SurfaceInteraction) -> Option<Color> {
        match self {
            Bsdf::Null(_) => Some(Color::WHITE),
            Bsdf::Mask(m) => Some(Color::splat(1.0 - m.opacity_at(si.uv))),
            Bsdf::ThinDielectric(t) => Some(t.specular_transmittance.eval(si.uv) * (1.0 - t.reflectance(si.wi.z))),
            _ => None,
        }
    }

    /// Whether [`Bsdf::null_transmission`] is `Some` (the BSDFs a shadow ray may pass).
    #[inline]
    pub fn has_null_transmission(&self) -> bool {
        matches!(self, Bsdf::Null(_) | Bsdf::Mask(_) | Bsdf::ThinDielectric(_))
    }

    /// Whether a sampled lobe of this BSDF passes straight through as Mitsuba 3 flags `Null`
    /// (a mask's pass-through, a thin dielectric's transmission): volpath counts no depth for
    /// it and keeps the last real vertex's density for emission MIS.
    #[inline]
    pub fn is_null_lobe(&self, flags: BsdfFlags) -> bool {
        flags.contains(BsdfFlags::NULL)
            || (matches!(self, Bsdf::ThinDielectric(_)) && flags.contains(BsdfFlags::DELTA_TRANSMISSION))
    }
    /// Roughness for "specular or not" decisions (e.g. where photon mapping stores photons):
    /// the largest roughness among the BSDF's lobes — 0 for delta lobes, the (largest)
    /// microfacet alpha for glossy ones, infinity for diffuse ones. Plastics have a diffuse
    /// lobe and report infinity, so does `phong` unless its diffuse reflectance is black (then
    /// the Beckmann-equivalent sqrt(2/(n + 2)) of its exponent); a mask reports its nested BSDF
    /// (the pass-through is not a scattering event).
    pub fn roughness(&self) -> f32 {
        match self {
            Bsdf::Diffuse(_) | Bsdf::Plastic(_) | Bsdf::RoughPlastic(_) => f32::INFINITY,
            Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) | Bsdf::Conductor(_) => 0.0,
            Bsdf::RoughConductor(b) => b.alpha_u.max_value().max(b.alpha_v.max_value()),
            Bsdf::RoughDielectric(b) => b.alpha_u.max_value().max(b.alpha_v.max_value()),
            Bsdf::Phong(b) if b.diffuse_reflectance.max_value() > 0.0 => f32::INFINITY,
            Bsdf::Phong(b) => b.lobe_roughness(),
            Bsdf::TwoSided(b) => b.front.roughness().max(b.back.roughness()),
            Bsdf::Mask(b) => b.nested.roughness(),
            Bsdf::NormalMap(b) => b.nested.roughness(),
            Bsdf::BumpMap(b) => b.nested.roughness(),
            Bsdf::Principled(b) => b.roughness(),
            Bsdf::PrincipledThin(b) => b.roughness(),
            Bsdf::BlendBsdf(b) => b.nested[0].roughness().max(b.nested[1].roughness()),
            // Not a scattering event (and never hit: see `null`).
            Bsdf::Null(_) => 0.0,
        }
    }

    /// Union of the lobes of this BSDF.
    #[inline]
    pub fn flags(&self) -> BsdfFlags {
        dispatch!(self, b => b.flags())
    }

    #[inline]
    pub(crate) fn eval_local(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        dispatch!(self, b => b.eval(mode, si, wo))
    }

    #[inline]
    pub(crate) fn pdf_local(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        dispatch!(self, b => b.pdf(mode, si, wo))
    }

    #[inline]
    pub(crate) fn sample_local(
        &self,
        mode: TransportMode,
        si: &SurfaceInteraction,
        u1: f32,
        u2: Vec2,
    ) -> Option<LocalSample> {
        dispatch!(self, b => b.sample(mode, si, u1, u2))
    }

    /// f(wi, wo)·|cos θo| for the world-space direction `wo`, with the shading-normal
    /// correction for [`TransportMode::Importance`].
    #[inline]
    pub fn eval(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let wo_local = si.to_local(wo);
        let Some(corr) = shading_correction(mode, si, wo, wo_local) else {
            return Color::BLACK;
        };
        let f = self.eval_local(mode, si, wo_local) * corr;
        if f.is_valid() {
            f
        } else {
            Color::BLACK
        }
    }

    /// Solid-angle pdf of [`Bsdf::sample`] producing the world-space `wo` (0 for pairs the
    /// shading-normal check rejects, as `sample` discards them).
    #[inline]
    pub fn pdf(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let wo_local = si.to_local(wo);
        if shading_correction(mode, si, wo, wo_local).is_none() {
            return 0.0;
        }
        let p = self.pdf_local(mode, si, wo_local);
        if p.is_finite() && p > 0.0 {
            p
        } else {
            0.0
        }
    }

    /// [`Bsdf::eval`] of `wo` with the forward density [`Bsdf::pdf`] of `wo` and the reverse
    /// density (of `si.wi` when the path arrives from `wo`), sharing the frame change and the
    /// shading-normal check: what a bidirectional connection needs, in one call.
    #[inline]
    pub fn eval_pdfs(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> (Color, f32, f32) {
        let wo_local = si.to_local(wo);
        let Some(corr) = shading_correction(mode, si, wo, wo_local) else {
            return (Color::BLACK, 0.0, 0.0);
        };
        let (f, fwd, rev) = self.eval_pdfs_local(mode, si, wo_local);
        let f = f * corr;
        (if f.is_valid() { f } else { Color::BLACK }, fwd, rev)
    }

    /// The forward and reverse densities of [`Bsdf::eval_pdfs`] without the BSDF value.
    #[inline]
    pub fn pdfs(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> (f32, f32) {
        let wo_local = si.to_local(wo);
        if shading_correction(mode, si, wo, wo_local).is_none() {
            return (0.0, 0.0);
        }
        self.pdfs_local(mode, si, wo_local)
    }

    /// Forward and reverse densities for a local `wo` that passed the shading-normal check
    /// (the check is symmetric in the two directions).
    #[inline]
    fn pdfs_local(&self, mode: TransportMode, si: &SurfaceInteraction, wo_local: Vec3) -> (f32, f32) {
        let (fwd, rev) = match self.shared_eval_pdfs(si, wo_local) {
            Some((_, fwd, rev)) => (fwd, rev),
            None => {
                let fwd = self.pdf_local(mode, si, wo_local);
                let mut rev_si = *si;
                rev_si.wi = wo_local;
                (fwd, self.pdf_local(mode, &rev_si, si.wi))
            }
        };
        (clean_pdf(fwd), clean_pdf(rev))
    }

    /// `eval_local` and [`Bsdf::pdfs_local`] together.
    #[inline]
    fn eval_pdfs_local(&self, mode: TransportMode, si: &SurfaceInteraction, wo_local: Vec3) -> (Color, f32, f32) {
        match self.shared_eval_pdfs(si, wo_local) {
            Some((f, fwd, rev)) => (f, clean_pdf(fwd), clean_pdf(rev)),
            None => {
                let (fwd, rev) = self.pdfs_local(mode, si, wo_local);
                (self.eval_local(mode, si, wo_local), fwd, rev)
            }
        }
    }

    /// The common reflectors (diffuse, Phong) give value, forward and reverse density in one
    /// call (no copy of the interaction, one cos^n for Phong; bit-identical to the separate
    /// calls); `None` for the others, which evaluate the reverse density on a copy of the
    /// interaction with the directions swapped.
    #[inline]
    fn shared_eval_pdfs(&self, si: &SurfaceInteraction, wo_local: Vec3) -> Option<(Color, f32, f32)> {
        match self {
            Bsdf::Diffuse(b) => Some(b.eval_pdfs(si, wo_local)),
            Bsdf::Phong(b) => Some(b.eval_pdfs(si, wo_local)),
            _ => None,
        }
    }

    /// Samples a direction. Returns `None` for an absorbed sample or an invalid weight.
    #[inline(always)]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        let ls = self.sample_local(mode, si, u1, u2)?;
        let wo = si.to_world(ls.wo);
        let corr = shading_correction(mode, si, wo, ls.wo)?;
        let weight = ls.weight * corr;
        if !positive_finite(ls.pdf) || !weight.is_valid() || weight.is_black() {
            return None;
        }
        Some(BsdfSample { wo, pdf: ls.pdf, weight, eta: ls.eta, flags: ls.flags })
    }
}

/// True for a finite value > 0 (false for NaN).
#[inline]
pub(crate) fn positive_finite(x: f32) -> bool {
    x > 0.0 && x.is_finite()
}

/// A density, or 0 where it is not a finite positive number.
#[inline]
fn clean_pdf(p: f32) -> f32 {
    if positive_finite(p) {
        p
    } else {
        0.0
    }
}

/// The bound of the importance-mode shading-normal factor in [`shading_correction`].
///
/// Unbounded, the factor |wi·ns| |wo·ng| / (|wi·ng| |wo·ns|) grows without limit as wi or wo
/// approaches the geometric tangent plane while staying away from the shading one, and the
/// second moment of a light-path weight carrying it diverges (logarithmically: the density of
/// such directions vanishes like |cos| while the weight grows like 1/|cos|), so photons and
/// light-tracer splats on smooth-shaded low-poly meshes show fireflies that never average out.
///
/// Rule: the factor is clamped to this bound. Bias: where the factor exceeds it — a direction
/// within about δ/9 of the geometric tangent plane, for a shading normal tilted by δ from
/// the geometric one — importance transport keeps 10/F of the contribution, so light paths
/// and photons come out slightly darker than radiance transport there (never brighter);
/// radiance transport and meshes without shading normals are unchanged. Measured on a 12×6
/// smooth-shaded sphere (`tests/shading_normal_factor.rs`, `bench/RESULTS.md`): the light
/// tracer's image mean −0.28 % (paired seeds), its largest single-iteration pixel 82 → 23.
pub const SHADING_CORRECTION_MAX: f32 = 10.0;

/// Shading-normal handling shared by every BSDF (Veach 1997, §5.3).
/// * No pair is rejected for lying on other sides of the geometric and the shading surface:
///   BSDFs work in the shading frame, and the walk's next medium follows the geometric side
///   of the new direction (`Shape::target_medium`), as in Mitsuba 3 (`path`, `volpath`: no such
///   check) and pbrt-v4. Veach's consistency check (discard such pairs, against light leaks)
///   removed light Mitsuba keeps: smooth-shaded meshes came out darker along their facets'
///   rims (dielectrics most, whose rim paths all go through such pairs): mitsuba-data's
///   `homo_dielectric_envmap` −0.36 % in the image mean, z = −7.3, now −0.005 %, z = −0.1
///   (`tests/reference/media_lowpoly_glass.json`, bench/RESULTS.md). Both transport modes
///   follow the same rule, so the techniques of the bidirectional estimators still sample one
///   integrand.
/// * For importance transport the adjoint BSDF needs the factor
///   |wi·ns| |wo·ng| / (|wi·ng| |wo·ns|) (Veach 1997, eq. 5.19), clamped to
///   [`SHADING_CORRECTION_MAX`] (see there for the bias).
///
/// Returns `None` where that factor is undefined (importance transport with a direction in the
/// geometric tangent plane or in the shading one).
#[inline]
pub fn shading_correction(mode: TransportMode, si: &SurfaceInteraction, wo: Vec3, wo_local: Vec3) -> Option<f32> {
    match mode {
        TransportMode::Radiance => Some(1.0),
        TransportMode::Importance => {
            let wi_ng = si.to_world(si.wi).dot(si.ng);
            let num = si.wi.z.abs() * wo.dot(si.ng).abs();
            let den = wi_ng.abs() * wo_local.z.abs();
            if den > 0.0 {
                Some((num / den).min(SHADING_CORRECTION_MAX))
            } else {
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Frame;

    /// A pair on other sides of the geometric and the shading surface is kept (Mitsuba 3):
    /// under a shading normal tilted by 0.3 rad, a diffuse BSDF lit from just below the
    /// geometric tangent plane (but above the shading one) evaluates to (ρ/π)·cos θs in both
    /// transport modes, and its sample towards there has weight ρ. (The consistency check
    /// that dropped such pairs darkened smooth-shaded meshes along their rims.)
    #[test]
    fn pairs_across_the_geometric_surface_are_kept() {
        let ns = Vec3::new(0.3f32.sin(), 0.0, 0.3f32.cos());
        let mut si = SurfaceInteraction::with_local_frame(Vec3::Z);
        si.sh_frame = Frame::from_normal_tangent(ns, Vec3::X);
        si.wi = si.to_local(Vec3::new(0.0, 0.6, 0.8));
        // Below the geometric surface (z < 0), above the shading one.
        let wo = Vec3::new(1.0, 0.0, -0.1).normalize();
        let wo_local = si.to_local(wo);
        assert!(wo.dot(si.ng) < 0.0 && wo_local.z > 0.0);
        let bsdf = Bsdf::Diffuse(Diffuse::new(crate::texture::Texture::constant(0.5)));
        for mode in [TransportMode::Radiance, TransportMode::Importance] {
            let corr = shading_correction(mode, &si, wo, wo_local).expect("kept");
            let f = bsdf.eval(mode, &si, wo);
            let expected = 0.5 / std::f32::consts::PI * wo_local.z * corr;
            assert!((f.r - expected).abs() <= 1e-5 * expected, "{mode:?}: {f:?} vs {expected}");
            assert!(bsdf.pdf(mode, &si, wo) > 0.0, "{mode:?}");
        }
    }

    /// The importance-mode factor stays within [`SHADING_CORRECTION_MAX`] for directions
    /// grazing the geometric surface under a tilted shading normal (unbounded before: 1/cos),
    /// equals Veach's factor where that is smaller, and radiance mode is untouched.
    #[test]
    fn importance_factor_is_bounded_at_grazing_angles() {
        let ns = Vec3::new(0.3f32.sin(), 0.0, 0.3f32.cos());
        let mut si = SurfaceInteraction::with_local_frame(Vec3::Z);
        si.sh_frame = Frame::from_normal_tangent(ns, Vec3::X);
        let wo = Vec3::new(0.0, 0.6, 0.8);
        for (eps, grazing) in [(1e-4f32, true), (1e-2, true), (0.3, false)] {
            // wi just above the geometric tangent plane, on the side the shading normal leans to.
            let wi = Vec3::new(1.0, 0.0, eps).normalize();
            si.wi = si.to_local(wi);
            let veach = wi.dot(ns).abs() * wo.dot(si.ng).abs() / (wi.dot(si.ng).abs() * wo.dot(ns).abs());
            let f = shading_correction(TransportMode::Importance, &si, wo, si.to_local(wo)).expect("consistent sides");
            assert_eq!(veach > SHADING_CORRECTION_MAX, grazing, "eps {eps}: factor {veach}");
            // Veach's factor is ~3000 at eps = 1e-4; the clamped one is at most 10.
            assert!(f <= 10.0, "eps {eps}: factor {f}");
            assert!(
                (f - veach.min(SHADING_CORRECTION_MAX)).abs() <= 1e-5 * veach.min(10.0),
                "eps {eps}: {f} vs {veach}"
            );
            assert_eq!(shading_correction(TransportMode::Radiance, &si, wo, si.to_local(wo)), Some(1.0));
        }
    }
}
