//! The stored photon: a compact 24-byte record, after Jensen's (2001, ch. 6: position, RGBE
//! power, θ/φ direction bytes and a split-plane flag) with more precise flux and directions.
//!
//! | bytes  | field           | encoding                                                        |
//! |--------|-----------------|-----------------------------------------------------------------|
//! | 0..12  | `position`      | 3 × f32                                                          |
//! | 12..18 | flux mantissas  | 3 × u16 sharing one exponent ("RGB16E8")                         |
//! | 18..20 | direction `wi`  | octahedral, 2 × snorm8 (Cigolle et al. 2014, "oct16")            |
//! | 20..22 | normal          | octahedral, 2 × snorm8; a volume photon's medium index instead   |
//! | 22     | flux exponent   | biased shared exponent, 0 = black                                |
//! | 23     | flags           | bits 0–1: kd-tree split axis; bits 2–7: depth (saturates at 63)  |
//!
//! Precision (asserted by the unit tests below):
//! * flux: every channel within 2⁻¹⁶ · max(r, g, b) of its value (round to nearest), over the
//!   whole positive f32 range above ~4·10⁻³⁴. Jensen's 4-byte RGBE keeps only 8 mantissa bits:
//!   photons of one light all share one flux value, so its rounding error (up to 0.4 %) would
//!   be a *systematic* bias of the estimate, not noise. Three u16 mantissas make it negligible
//!   and still fit the 24 bytes that alignment gives a 21-byte record anyway.
//! * directions: at most 0.65° from the encoded unit vector (the encoder picks the best of the
//!   four neighbouring grid points, as Cigolle et al. 2014 suggest); ±x, ±y, ±z are exact.
//!
//! **Volume photons** ([`Photon::in_medium`]) have no normal: the slot holds the index of the
//! medium the photon scattered in (u16, [`MAX_MEDIUM_TAG`]), so that a volume estimate gathers
//! only the photons of its query's medium ([`Photon::medium`]); the record stays 24 bytes.

use crate::math::Color;
use glam::{Vec2, Vec3};

use crate::spatial::kdtree::KdPoint;

/// A photon stored on a surface.
///
/// Conventions (as for BSDFs, see `crate::bsdf`): `direction` is `wi`, the unit vector pointing
/// away from the surface towards where the photon came from; the normal is flipped at
/// construction to lie on the side the photon arrived from, so that the normal filter of
/// [`radiance_estimate`](super::estimate::radiance_estimate) rejects photons that hit the other
/// side of a thin wall.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Photon {
    /// World-space position where the photon was stored.
    pub position: Vec3,
    flux_mantissa: [u16; 3],
    direction: u16,
    normal: u16,
    flux_exponent: u8,
    flags: u8,
}

/// Size of [`Photon`] in bytes.
pub const PHOTON_BYTES: usize = std::mem::size_of::<Photon>();

const AXIS_MASK: u8 = 0b11;
const DEPTH_SHIFT: u32 = 2;
/// Largest medium index a volume photon records (scenes with more media are refused by the
/// integrators that store volume photons, `job::registry::check_media`).
pub const MAX_MEDIUM_TAG: u32 = u16::MAX as u32;

/// Largest depth a photon can record; larger depths are stored as this value.
pub const MAX_STORED_DEPTH: u32 = 63;

impl Photon {
    /// A photon at `position` that arrived from direction `wi` (unit, pointing away from the
    /// surface) carrying `flux`, on a surface with normal `normal` (either orientation: it is
    /// flipped towards `wi`). `depth` is the tracer's bounce count for this vertex (e.g. 1 for
    /// the first hit after leaving the light); it saturates at [`MAX_STORED_DEPTH`].
    /// Negative, NaN or infinite flux channels are stored as 0.
    #[inline]
    pub fn new(position: Vec3, wi: Vec3, normal: Vec3, flux: Color, depth: u32) -> Photon {
        let normal = if normal.dot(wi) < 0.0 { -normal } else { normal };
        let (flux_mantissa, flux_exponent) = encode_rgb16e8(flux);
        Photon {
            position,
            flux_mantissa,
            direction: encode_octahedral(wi),
            normal: encode_octahedral(normal),
            flux_exponent,
            flags: (depth.min(MAX_STORED_DEPTH) as u8) << DEPTH_SHIFT,
        }
    }

    /// A volume photon: scattered at `position` in medium `medium` (the scene's index, at
    /// most [`MAX_MEDIUM_TAG`]), arriving from `wi` with `flux`. Its normal slot holds the
    /// medium index ([`Photon::medium`]); [`Photon::normal`] means nothing for it.
    #[inline]
    pub fn in_medium(position: Vec3, wi: Vec3, flux: Color, depth: u32, medium: u32) -> Photon {
        debug_assert!(medium <= MAX_MEDIUM_TAG, "medium index {medium} beyond the photon's tag");
        let (flux_mantissa, flux_exponent) = encode_rgb16e8(flux);
        Photon {
            position,
            flux_mantissa,
            direction: encode_octahedral(wi),
            normal: medium.min(MAX_MEDIUM_TAG) as u16,
            flux_exponent,
            flags: (depth.min(MAX_STORED_DEPTH) as u8) << DEPTH_SHIFT,
        }
    }

    /// The medium index of a volume photon ([`Photon::in_medium`]; for a surface photon the
    /// raw bits of its normal).
    #[inline]
    pub fn medium(&self) -> u32 {
        self.normal as u32
    }

    /// The photon's flux (power), decoded.
    #[inline]
    pub fn flux(&self) -> Color {
        decode_rgb16e8(self.flux_mantissa, self.flux_exponent)
    }

    /// Replaces the flux (e.g. to rescale a finished map by 1/N emitted) without re-encoding
    /// the directions. Invalid channels are stored as 0.
    #[inline]
    pub fn set_flux(&mut self, flux: Color) {
        (self.flux_mantissa, self.flux_exponent) = encode_rgb16e8(flux);
    }

    /// Unit direction towards where the photon came from (`wi`), decoded.
    #[inline]
    pub fn direction(&self) -> Vec3 {
        decode_octahedral(self.direction)
    }

    /// Unit surface normal on the side the photon arrived from, decoded.
    #[inline]
    pub fn normal(&self) -> Vec3 {
        decode_octahedral(self.normal)
    }

    /// The depth given at construction (saturated at [`MAX_STORED_DEPTH`]).
    #[inline]
    pub fn depth(&self) -> u32 {
        (self.flags >> DEPTH_SHIFT) as u32
    }
}

impl KdPoint for Photon {
    #[inline(always)]
    fn position(&self) -> Vec3 {
        self.position
    }
    #[inline(always)]
    fn split_axis(&self) -> usize {
        (self.flags & AXIS_MASK) as usize
    }
    #[inline(always)]
    fn set_split_axis(&mut self, axis: usize) {
        self.flags = (self.flags & !AXIS_MASK) | (axis.min(2) as u8);
    }
}

// ---------------------------------------------------------------------------------------------
// Shared-exponent RGB: three 16-bit mantissas and one 8-bit exponent.

/// Mantissa bits per channel.
const MANTISSA_BITS: i32 = 16;
/// Smallest and largest unbiased exponent e, where max(r, g, b) ∈ [2^(e−1), 2^e). The bounds
/// keep the decode scale 2^(e−16) a normal f32.
const EXP_MIN: i32 = -110;
const EXP_MAX: i32 = 128;
/// Stored byte = e + EXP_BIAS (17..=255); 0 means black.
const EXP_BIAS: i32 = 127;

/// 2^k as f32 for k in the normal range [−126, 127].
#[inline]
fn exp2i(k: i32) -> f32 {
    debug_assert!((-126..=127).contains(&k));
    f32::from_bits(((k + 127) as u32) << 23)
}

/// Encodes a colour as three 16-bit mantissas with a shared exponent, rounding to nearest.
/// Each channel's error is at most 2⁻¹⁶ · max(r, g, b). Invalid channels become 0.
pub fn encode_rgb16e8(c: Color) -> ([u16; 3], u8) {
    let c = c.sanitized();
    let m = c.max_component();
    if !(m > 0.0) {
        return ([0; 3], 0);
    }
    // For a normal float m = 1.f · 2^(E−127), so m ∈ [2^(e−1), 2^e) with e = E − 126.
    let biased = ((m.to_bits() >> 23) & 0xff) as i32;
    let mut e = (biased - 126).clamp(EXP_MIN, EXP_MAX);
    let quantize = |e: i32| {
        let scale = exp2i(MANTISSA_BITS - e);
        [c.r * scale, c.g * scale, c.b * scale].map(|x| x.round())
    };
    let mut q = quantize(e);
    if q.iter().any(|&x| x >= 65536.0) {
        // Rounding carried into the next power of two.
        if e < EXP_MAX {
            e += 1;
            q = quantize(e);
        }
    }
    (q.map(|x| x.min(65535.0) as u16), (e + EXP_BIAS) as u8)
}

/// Inverse of [`encode_rgb16e8`].
#[inline]
pub fn decode_rgb16e8(mantissa: [u16; 3], exponent: u8) -> Color {
    if exponent == 0 {
        return Color::BLACK;
    }
    let scale = exp2i(exponent as i32 - EXP_BIAS - MANTISSA_BITS);
    Color::new(mantissa[0] as f32 * scale, mantissa[1] as f32 * scale, mantissa[2] as f32 * scale)
}

// ---------------------------------------------------------------------------------------------
// Octahedral unit vectors, 2 × snorm8 (Cigolle et al. 2014, "A Survey of Efficient
// Representations for Independent Unit Vectors", JCGT 3(2)).

#[inline]
fn sign_not_zero(x: f32) -> f32 {
    if x >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Octahedral map of a unit vector to the square [−1, 1]².
#[inline]
fn octahedral_wrap(v: Vec3) -> Vec2 {
    let l1 = v.x.abs() + v.y.abs() + v.z.abs();
    let p = Vec2::new(v.x, v.y) / l1;
    if v.z >= 0.0 {
        p
    } else {
        Vec2::new((1.0 - p.y.abs()) * sign_not_zero(p.x), (1.0 - p.x.abs()) * sign_not_zero(p.y))
    }
}

#[inline]
fn octahedral_unwrap(p: Vec2) -> Vec3 {
    let z = 1.0 - p.x.abs() - p.y.abs();
    let v = if z >= 0.0 {
        Vec3::new(p.x, p.y, z)
    } else {
        Vec3::new((1.0 - p.y.abs()) * sign_not_zero(p.x), (1.0 - p.x.abs()) * sign_not_zero(p.y), z)
    };
    v.normalize()
}

#[inline]
fn snorm8(q: u8) -> f32 {
    (q as i8 as f32 * (1.0 / 127.0)).max(-1.0)
}

#[inline]
fn pack(qx: f32, qy: f32) -> u16 {
    (qx as i8 as u8 as u16) | ((qy as i8 as u8 as u16) << 8)
}

/// Encodes a direction (any length; zero or non-finite vectors encode +z) in 16 bits. The
/// encoder tries the four grid points around the exact octahedral coordinates and keeps the
/// one whose decoded direction is closest (the "precise" variant of Cigolle et al.).
///
/// The four candidates are decoded side by side, one SIMD lane each, with the operations of
/// [`decode_octahedral`] in the same order (IEEE division, square root and reciprocal are
/// exactly rounded in every lane), so the choice is bit-identical to decoding them one by one
/// (test `lane_wise_encoding_is_the_scalar_encoding`) at a fraction of the cost: photon
/// storage encodes two directions per photon and was 8–10 % of an sppm pass.
pub fn encode_octahedral(v: Vec3) -> u16 {
    use glam::Vec4;
    let v = if v.is_finite() && v.length_squared() > 0.0 { v.normalize() } else { Vec3::Z };
    let p = octahedral_wrap(v) * 127.0;
    let (x0, y0) = (p.x.floor().clamp(-127.0, 127.0), p.y.floor().clamp(-127.0, 127.0));
    // Lanes: (0, 0), (1, 0), (0, 1), (1, 1) grid steps from (x0, y0).
    let limit = Vec4::splat(127.0);
    let qx = (Vec4::splat(x0) + Vec4::new(0.0, 1.0, 0.0, 1.0)).min(limit);
    let qy = (Vec4::splat(y0) + Vec4::new(0.0, 0.0, 1.0, 1.0)).min(limit);
    // octahedral_unwrap of (qx, qy) / 127, lane by lane.
    let (px, py) = (qx / 127.0, qy / 127.0);
    let (ax, ay) = (px.abs(), py.abs());
    let z = Vec4::ONE - ax - ay;
    let upper = z.cmpge(Vec4::ZERO);
    let sign = |x: Vec4| Vec4::select(x.cmpge(Vec4::ZERO), Vec4::ONE, Vec4::NEG_ONE);
    let ux = Vec4::select(upper, px, (Vec4::ONE - ay) * sign(px));
    let uy = Vec4::select(upper, py, (Vec4::ONE - ax) * sign(py));
    // normalize(): u · (1 / √(u·u)); then the cosine to v, both dots summed x, y, z in turn.
    let inv = Vec4::ONE / Vec4::from_array((ux * ux + uy * uy + z * z).to_array().map(f32::sqrt));
    let cos = (ux * inv) * v.x + (uy * inv) * v.y + (z * inv) * v.z;
    let (qx, qy, cos) = (qx.to_array(), qy.to_array(), cos.to_array());
    let mut best = pack(x0, y0);
    let mut best_cos = f32::NEG_INFINITY;
    for i in 0..4 {
        if cos[i] > best_cos {
            best_cos = cos[i];
            best = pack(qx[i], qy[i]);
        }
    }
    best
}

/// Inverse of [`encode_octahedral`]: a unit vector.
#[inline]
pub fn decode_octahedral(e: u16) -> Vec3 {
    octahedral_unwrap(Vec2::new(snorm8(e as u8), snorm8((e >> 8) as u8)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{warp, Sampler};

    /// The encoder as first written, one candidate at a time.
    fn encode_octahedral_scalar(v: Vec3) -> u16 {
        let v = if v.is_finite() && v.length_squared() > 0.0 { v.normalize() } else { Vec3::Z };
        let p = octahedral_wrap(v) * 127.0;
        let (x0, y0) = (p.x.floor().clamp(-127.0, 127.0), p.y.floor().clamp(-127.0, 127.0));
        let mut best = pack(x0, y0);
        let mut best_cos = f32::NEG_INFINITY;
        for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let (qx, qy) = ((x0 + dx).min(127.0), (y0 + dy).min(127.0));
            let c = octahedral_unwrap(Vec2::new(qx, qy) / 127.0).dot(v);
            if c > best_cos {
                best_cos = c;
                best = pack(qx, qy);
            }
        }
        best
    }

    /// The SIMD encoder picks exactly the scalar one's code: for 2 M random directions, the
    /// axes, the octants' diagonals, grid points, non-unit and degenerate vectors.
    #[test]
    fn lane_wise_encoding_is_the_scalar_encoding() {
        let mut s = Sampler::new(11, 0, 0, 0);
        let mut special = vec![Vec3::ZERO, Vec3::NAN, Vec3::INFINITY, Vec3::new(1e-30, 0.0, 0.0)];
        for x in [-1.0f32, -0.5, 0.0, 0.5, 1.0] {
            for y in [-1.0f32, -0.5, 0.0, 0.5, 1.0] {
                for z in [-1.0f32, 0.0, 1.0] {
                    special.push(Vec3::new(x, y, z));
                }
            }
        }
        for q in -127..=127 {
            special.push(octahedral_unwrap(Vec2::new(q as f32 / 127.0, 0.3)));
            special.push(octahedral_unwrap(Vec2::new(-0.7, q as f32 / 127.0)) * 3.0);
        }
        let random = (0..2_000_000).map(|i| {
            let d = warp::square_to_uniform_sphere(s.next_2d());
            if i % 7 == 0 {
                d * 123.0
            } else {
                d
            }
        });
        for v in special.into_iter().chain(random) {
            assert_eq!(encode_octahedral(v), encode_octahedral_scalar(v), "{v:?}");
        }
    }

    #[test]
    fn photon_is_24_bytes_without_padding() {
        assert_eq!(PHOTON_BYTES, 24);
        assert_eq!(std::mem::align_of::<Photon>(), 4);
        assert_eq!(std::mem::offset_of!(Photon, flux_mantissa), 12);
        assert_eq!(std::mem::offset_of!(Photon, direction), 18);
        assert_eq!(std::mem::offset_of!(Photon, normal), 20);
        assert_eq!(std::mem::offset_of!(Photon, flux_exponent), 22);
        assert_eq!(std::mem::offset_of!(Photon, flags), 23);
    }

    fn assert_flux_close(c: Color) {
        let d = decode_rgb16e8(encode_rgb16e8(c).0, encode_rgb16e8(c).1);
        let bound = c.max_component() * 2f32.powi(-16) * 1.0001;
        for i in 0..3 {
            assert!((d[i] - c[i]).abs() <= bound, "{c:?} -> {d:?}: channel {i} off by {}", (d[i] - c[i]).abs());
        }
    }

    #[test]
    fn flux_error_is_below_2_pow_minus_16_of_the_max_channel() {
        let mut s = Sampler::new(1, 0, 0, 0);
        for _ in 0..200_000 {
            // Magnitudes from 1e-30 to 1e30, channels spread over 4 decades.
            let scale = 10f32.powf(60.0 * s.next_1d() - 30.0);
            let c = Color::new(s.next_1d(), s.next_1d(), s.next_1d()).map(|x| scale * 10f32.powf(-4.0 * x));
            assert_flux_close(c);
        }
        // Values just below a power of two round up into the next exponent.
        for k in -100..120 {
            let p = 2f32.powi(k);
            assert_flux_close(Color::new(p * (1.0 - 1e-7), p * 0.5, 0.0));
            assert_flux_close(Color::splat(p));
        }
        assert_flux_close(Color::new(f32::MAX, 1.0, 0.0));
        // Typical photon fluxes are represented to better than 2e-5 relative.
        let phi = Color::new(1.0e-6, 0.7e-6, 0.3e-6);
        assert_flux_close(phi);
    }

    #[test]
    fn flux_edge_cases() {
        assert_eq!(encode_rgb16e8(Color::BLACK), ([0; 3], 0));
        assert_eq!(decode_rgb16e8([0; 3], 0), Color::BLACK);
        let bad = Color::new(f32::NAN, -1.0, f32::INFINITY);
        assert_eq!(decode_rgb16e8(encode_rgb16e8(bad).0, encode_rgb16e8(bad).1), Color::BLACK);
        let half_bad = decode_rgb16e8(
            encode_rgb16e8(Color::new(f32::NAN, 2.0, -3.0)).0,
            encode_rgb16e8(Color::new(f32::NAN, 2.0, -3.0)).1,
        );
        assert_eq!(half_bad, Color::new(0.0, 2.0, 0.0));
        // Below ~4e-34 precision degrades gracefully towards 0 instead of wrapping.
        let tiny = Color::splat(1e-37);
        let d = decode_rgb16e8(encode_rgb16e8(tiny).0, encode_rgb16e8(tiny).1);
        assert!(d.max_component() <= 1.1e-37 && d.min_component() >= 0.0, "{d:?}");
    }

    #[test]
    fn octahedral_error_is_below_0_65_degrees() {
        let mut s = Sampler::new(2, 0, 0, 0);
        let mut worst = 0.0f32;
        for _ in 0..500_000 {
            let v = warp::square_to_uniform_sphere(s.next_2d());
            let d = decode_octahedral(encode_octahedral(v));
            assert!((d.length() - 1.0).abs() < 1e-6);
            worst = worst.max(d.dot(v).clamp(-1.0, 1.0).acos().to_degrees());
        }
        // 2·10⁷ samples give a worst case of 0.637°.
        assert!(worst < 0.65, "worst angular error {worst}°");
        for axis in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
            assert_eq!(decode_octahedral(encode_octahedral(axis)), axis);
        }
        assert_eq!(decode_octahedral(encode_octahedral(Vec3::ZERO)), Vec3::Z);
        assert_eq!(decode_octahedral(encode_octahedral(Vec3::NAN)), Vec3::Z);
        // Every code decodes to a unit vector, including the unused snorm value −128.
        for e in 0..=u16::MAX {
            assert!((decode_octahedral(e).length() - 1.0).abs() < 1e-5, "code {e:#x}");
        }
    }

    #[test]
    fn photon_round_trip_and_flags() {
        let wi = Vec3::new(0.3, 0.4, 0.5).normalize();
        let n = Vec3::new(0.0, 0.0, -1.0);
        let mut p = Photon::new(Vec3::new(1.0, 2.0, 3.0), wi, n, Color::new(0.5, 0.25, 0.125), 7);
        assert_eq!(p.position, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(p.flux(), Color::new(0.5, 0.25, 0.125));
        assert!(p.direction().dot(wi) > 0.9999);
        // The normal was flipped towards wi.
        assert_eq!(p.normal(), Vec3::Z);
        assert_eq!(p.depth(), 7);
        for axis in [2, 1, 0, 2] {
            p.set_split_axis(axis);
            assert_eq!(p.split_axis(), axis);
            assert_eq!(p.depth(), 7);
        }
        let before = p;
        p.set_flux(Color::new(2.0, 1.0, 0.5));
        assert_eq!(p.flux(), Color::new(2.0, 1.0, 0.5));
        assert_eq!((p.direction(), p.normal(), p.depth(), p.split_axis()), (before.direction(), before.normal(), 7, 2));
        let deep = Photon::new(Vec3::ZERO, wi, n, Color::WHITE, 1000);
        assert_eq!(deep.depth(), MAX_STORED_DEPTH);
        assert_eq!(deep.split_axis(), 0);
    }

    /// A volume photon keeps its medium tag through the kd-tree's split flags and flux
    /// rescaling, and its direction, depth and flux as a surface photon does.
    #[test]
    fn volume_photon_keeps_its_medium() {
        let wi = Vec3::new(-0.2, 0.9, 0.1).normalize();
        for m in [0u32, 1, 7, 300, MAX_MEDIUM_TAG] {
            let mut p = Photon::in_medium(Vec3::ONE, wi, Color::new(0.5, 0.25, 0.125), 5, m);
            assert_eq!((p.medium(), p.depth(), p.flux()), (m, 5, Color::new(0.5, 0.25, 0.125)));
            assert!(p.direction().dot(wi) > 0.9999);
            p.set_split_axis(1);
            p.set_flux(Color::splat(3.0));
            assert_eq!((p.medium(), p.depth(), p.split_axis(), p.flux()), (m, 5, 1, Color::splat(3.0)));
        }
        assert_eq!(PHOTON_BYTES, 24);
    }
}
