//! `ppb` — progressive photon beams (Jarosz, Nowrouzezahrai, Thomas, Sloan & Zwicker 2011,
//! "Progressive photon beams"), built on the photon beams of Jarosz, Nowrouzezahrai, Sadeghi &
//! Jensen 2011 ("A comprehensive theory of volumetric radiance estimation using photon points
//! and beams", §5 and eq. 26 there: the beam × beam estimate with its 1D blur).
//!
//! **A pass** (pass i, 1-based; passes are independent, so they checkpoint, resume and
//! distribute like pppm's: [`crate::passes`]):
//! 1. *Light side.* `photons_per_pass` light subpaths ([`sample_emission`], the shared
//!    [`walk`] with Jensen's albedo roulette, null boundaries crossed without a vertex). Every
//!    segment that crosses a medium leaves a **photon beam** ([`Beam`], 32 bytes): its origin,
//!    direction, the flux Φ at its start (already divided by the pass's paths) and a length —
//!    `beam_type = long`: to the next surface (the transmittance along the beam enters the
//!    estimate, §5.1 "long beams"), `short`: to the sampled collision (an unbiased
//!    stand-in for that transmittance: P(collision beyond s) = T(s) in a medium whose σ_t is
//!    grey). Every non-specular surface hit after at least one scattering leaves a surface
//!    photon (the first hit is direct light, which next-event estimation counts).
//!    The beams of each medium go into a [`BoundsBvh`] over their boxes widened by the pass's
//!    beam radius; the surface photons into a [`HashGrid`].
//! 2. *Camera side.* One camera sample per pixel (its offset drawn from the film's filter, as
//!    pppm's eye paths): the ray follows specular surfaces (glass always; rougher than
//!    `specular_threshold` stops it, [`is_specular`]) and null boundaries, collecting emission.
//!    Each segment through a medium is a **query beam** over its whole length, with the
//!    transmittance from the camera side (long query beams), and the throughput takes the
//!    segment's transmittance (closed form; no distance sampling on the camera side).
//!    Along it (Jarosz et al. 2011, eq. 26):
//!    L_m = Σ_beams k_r(u) / sin θ · σ_s · f(θ_p) · T(t_q) · T(t_b) · Φ_b,
//!    u the distance between the two lines at their closest points (t_q on the query, t_b on
//!    the beam; both must lie on their segments, [`beam_on_segment`]), θ the angle between
//!    them, k_r the 1D kernel normalised over [−r, r] ([`Kernel::weight_1d`]), f the phase
//!    function for the camera direction and the beam's. With `single_scattering = nee` (the
//!    default) the beams straight from a light (no vertex before them: light that reaches
//!    the medium through null boundaries only) are left out, and each query segment adds
//!    single scattering by next-event estimation at one distance sampled equiangularly
//!    towards a light point (Kulla & Fajardo 2012; [`single_scatter`]) — the split the
//!    surfaces make, whose photons start after the first scattering. Light focused by glass
//!    (the volumetric caustic) and multiple scattering stay with the beams, which NEE cannot
//!    reach. At the first non-specular surface:
//!    next-event estimation (through media and null boundaries, no MIS: the camera path ends
//!    there) plus the surface photon estimate Σ f_r Φ_p / (π r_s²) (as pppm's).
//! 3. *Radii* (SmallUPBP's schedules, the kernel's dimension d in the exponent):
//!    r_i = r_1 · i^((α−1)/d), d = 1 for beam × beam, d = 2 for the surface estimate.
//!
//! The image is the mean of the passes' images: the bias falls with the radii, the variance of
//! the mean with the passes (Knaus & Zwicker 2011's analysis, which Jarosz, Nowrouzezahrai,
//! Thomas et al. 2011 §4 carry to beams).
//!
//! **Bias.** The beam × beam kernel is symmetric, so inside a smooth beam field its bias is
//! O(r²); where its support leaves the medium (beams and query segments within r of a medium's
//! boundary are cut there) it loses a share of order r, which dominates: measured first order
//! (0.8–1.0 per halving of r on dense fog, `tests/ppb.rs`, bench/RESULTS.md). The 1/sin θ
//! factor is unbiased but heavy-tailed towards parallel pairs (skipped below
//! [`crate::spatial::beams::MIN_SIN_THETA`]).
//!
//! Depth as volpath counts it: a path of k real scatterings (camera specular vertices, the
//! query point or surface vertex, the light subpath's scatterings before the beam or photon)
//! counts when k < `max_depth` (the beam and photon records keep their light-side count).
//!
//! Media: homogeneous ones. A heterogeneous medium is refused by name
//! ([`check_scene`]); short beams also need a grey σ_t (the collision probability then is the
//! transmittance); long beams take chromatic media.
//!
//! **Memory.** A beam is 32 bytes ([`Beam`]). The BVH holds pieces of the beams
//! `piece_factor` beam radii long (a long beam's single box would meet most queries: 8× slower
//! on fog_caustic); each piece costs its 4-byte code in the BVH's order (beam index and piece
//! number, no index array besides) and its share of the 32-byte nodes. The pieces are kept
//! within [`BEAM_BYTES_BUDGET`] (64 MiB, beams included; 64 MiB per million above a million
//! beams): where the default pieces would exceed it, they are lengthened until the beams fit,
//! so a million beams fit in 64 MiB at any `piece_factor` (`tests::a_million_beams_fit_in_64_mib`: whole beams 52.9 B a
//! beam, default pieces capped to ≈ 63 B); below the budget (every pass of the defaults) the
//! pieces are the `piece_factor` ones. Building the BVH needs 28 bytes of boxes and codes per
//! piece besides, freed after the build.
//!
//! | parameter (`<integrator type="ppb">`) | default | meaning |
//! |---|---|---|
//! | photons_per_pass (photonCount) | 4 000 | light subpaths per pass (≥ 1; the best of 1 000–16 000 on fog_caustic at 256²/60 s, bench/RESULTS.md) |
//! | beam_radius                 | 0      | initial beam radius r_1 (world units, ≥ 0); 0: automatic, 1.5 · scene radius / max(width, height) (equal-time sweep 0.25–4× on fog_caustic: flat from 0.25× to 2×, bench/RESULTS.md) |
//! | initial_radius (initialRadius) | 0   | initial radius of the surface estimate (≥ 0); 0: automatic, 12 · scene radius / max(width, height) (pppm's factor is 5, with 25× ppb's photons per pass; 12 measured best of 5–17 on fog_caustic at 256²/60 s) |
//! | alpha                       | 2/3    | radius reduction α ∈ (0, 1) |
//! | beam_type                   | long   | `long` (to the surface, transmittance in the estimate) or `short` (to the sampled collision) |
//! | single_scattering           | nee    | `nee`: single scattering from the lights by next-event estimation at one equiangular distance per query segment, the beams straight from a light left out; `beams`: every beam (bench/RESULTS.md) |
//! | max_depth (maxDepth)        | -1     | longest path in real scatterings + 1, as volpath (-1: unbounded) |
//! | rr_depth (rrDepth)          | 5      | light subpaths start Russian roulette at this depth (≥ 1) |
//! | specular_threshold          | 0.1    | roughness below which a surface is specular for the camera path |
//! | piece_factor                | 16     | BVH pieces of beams, in beam radii (≥ 0; 0: whole beams, least memory) |
//! | hide_emitters               | false  | camera rays do not see emitters directly |

use crate::bsdf::{Bsdf, BsdfFlags, TransportMode};
use crate::film::PixelFilter;
use crate::geometry::SurfaceInteraction;
use crate::math::{Color, Sampler};
use crate::medium::MediumKind;
use crate::photon::tracer::{is_specular, MAX_BOUNCES};
use crate::photon::EstimateSettings;
use crate::scene::params::ParamSet;
use crate::scene::{Scene, SceneError};
use crate::spatial::beams::{beam_bounds, beam_on_segment, BoundsBvh};
use crate::spatial::{HashGrid, Kernel};
use crate::transport::march::single_scatter;
use crate::transport::{
    next_event_in, sample_emission, walk, LightStrategy, MisConsts, NeeOrigin, Roulette, SubpathState, Vertex, Visit,
    WalkSettings,
};
use glam::Vec3;
use rayon::prelude::*;

/// Short or long photon beams (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BeamType {
    Short,
    Long,
}

impl BeamType {
    pub fn name(self) -> &'static str {
        match self {
            BeamType::Short => "short",
            BeamType::Long => "long",
        }
    }
}

/// How `ppb` estimates single scattering from the lights (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SingleScatter {
    /// Next-event estimation at one equiangular distance sample per query segment
    /// ([`crate::transport::march::single_scatter`]); the beams straight from a light are
    /// left out of the beam estimate.
    Nee,
    /// Every beam, those straight from a light included (Jarosz et al.'s estimator alone).
    Beams,
}

impl SingleScatter {
    pub fn name(self) -> &'static str {
        match self {
            SingleScatter::Nee => "nee",
            SingleScatter::Beams => "beams",
        }
    }
}

/// The settings of `ppb`; the table in the module documentation lists them with defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct PpbSettings {
    pub photons_per_pass: usize,
    /// World units; 0 = automatic.
    pub beam_radius: f32,
    /// World units; 0 = automatic.
    pub initial_radius: f32,
    pub alpha: f32,
    pub beam_type: BeamType,
    pub single_scatter: SingleScatter,
    pub max_depth: i32,
    pub rr_depth: i32,
    pub specular_threshold: f32,
    pub hide_emitters: bool,
    /// The beam kernel (tests break its normalisation through this; the loader has no name
    /// for it).
    pub kernel: Kernel,
    /// Factor on the beam kernel: 1 (tests break the normalisation with it to show that they
    /// notice; the loader has no name for it).
    pub kernel_scale: f32,
    /// The BVH holds pieces of beams `piece_factor` beam radii long (0: whole beams).
    pub piece_factor: f32,
}

impl Default for PpbSettings {
    fn default() -> Self {
        PpbSettings {
            photons_per_pass: 4_000,
            beam_radius: 0.0,
            initial_radius: 0.0,
            alpha: 2.0 / 3.0,
            beam_type: BeamType::Long,
            single_scatter: SingleScatter::Nee,
            max_depth: -1,
            rr_depth: 5,
            specular_threshold: 0.1,
            hide_emitters: false,
            kernel: Kernel::Constant,
            piece_factor: 16.0,
            kernel_scale: 1.0,
        }
    }
}

impl PpbSettings {
    /// `ppb`'s settings from a parameter set (XML, `-P`, Python).
    pub fn from_params(p: &ParamSet) -> Result<PpbSettings, SceneError> {
        let d = PpbSettings::default();
        let name = |snake: &'static str, camel: &'static str| if p.has(camel) { camel } else { snake };
        let n = name("photons_per_pass", "photonCount");
        let photons_per_pass = p.int_in(n, d.photons_per_pass as i64, 1, u32::MAX as i64)? as usize;
        let radius = |n: &'static str, default: f32| -> Result<f32, SceneError> {
            let v = p.float(n, default)?;
            if !(v >= 0.0) || !v.is_finite() {
                return Err(p.error_at(
                    n,
                    format!("parameter '{n}' of {} is {v}; expected a finite value ≥ 0 (0: automatic)", p.what()),
                ));
            }
            Ok(v)
        };
        let beam_radius = radius("beam_radius", d.beam_radius)?;
        let initial_radius = radius(name("initial_radius", "initialRadius"), d.initial_radius)?;
        let alpha = p.float("alpha", d.alpha)?;
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(p.error_at(
                "alpha",
                format!("parameter 'alpha' of {} is {alpha}; expected a value in (0, 1)", p.what()),
            ));
        }
        let beam_type =
            p.choice("beam_type", BeamType::Long, &[("long", BeamType::Long), ("short", BeamType::Short)])?;
        let single_scatter = p.choice(
            "single_scattering",
            d.single_scatter,
            &[("nee", SingleScatter::Nee), ("beams", SingleScatter::Beams)],
        )?;
        let specular_threshold = p.float("specular_threshold", d.specular_threshold)?;
        if !(specular_threshold >= 0.0) || !specular_threshold.is_finite() {
            return Err(p.error_at(
                "specular_threshold",
                format!(
                    "parameter 'specular_threshold' of {} is {specular_threshold}; expected a finite value ≥ 0",
                    p.what()
                ),
            ));
        }
        Ok(PpbSettings {
            photons_per_pass,
            beam_radius,
            initial_radius,
            alpha,
            beam_type,
            single_scatter,
            max_depth: p.int_in(name("max_depth", "maxDepth"), d.max_depth as i64, -1, i32::MAX as i64)? as i32,
            rr_depth: p.int_in(name("rr_depth", "rrDepth"), d.rr_depth as i64, 1, i32::MAX as i64)? as i32,
            specular_threshold,
            hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
            kernel: d.kernel,
            kernel_scale: 1.0,
            piece_factor: {
                let v = p.float("piece_factor", d.piece_factor)?;
                if !(v >= 0.0) || !v.is_finite() {
                    return Err(p.error_at(
                        "piece_factor",
                        format!(
                            "parameter 'piece_factor' of {} is {v}; expected a finite value ≥ 0 (0: whole beams)",
                            p.what()
                        ),
                    ));
                }
                v
            },
        })
    }

    /// r_1 of the beam estimate.
    pub fn initial_beam_radius(&self, scene: &Scene) -> f32 {
        if self.beam_radius > 0.0 {
            self.beam_radius
        } else {
            1.5 * scene.radius / scene.camera.width.max(scene.camera.height).max(1) as f32
        }
    }

    /// r_1 of the surface estimate.
    pub fn initial_surface_radius(&self, scene: &Scene) -> f32 {
        if self.initial_radius > 0.0 {
            self.initial_radius
        } else {
            12.0 * scene.radius / scene.camera.width.max(scene.camera.height).max(1) as f32
        }
    }

    /// The radii of pass `i` (1-based): r_1 · i^((α−1)/d), d = 1 for beams, 2 for surfaces
    /// (module documentation).
    pub fn radii(&self, scene: &Scene, i: u32) -> (f32, f32) {
        (
            radius_schedule(self.initial_beam_radius(scene), self.alpha, i, 1),
            radius_schedule(self.initial_surface_radius(scene), self.alpha, i, 2),
        )
    }
}

/// r_i = r_1 · i^((α−1)/d) for pass `i` (1-based) of a kernel of dimension `d` (SmallUPBP's
/// schedules; α clamped into (0, 1]).
pub fn radius_schedule(r1: f32, alpha: f32, i: u32, d: u32) -> f32 {
    let a = if alpha.is_nan() { 2.0 / 3.0 } else { (alpha as f64).clamp(1e-3, 1.0) };
    (r1 as f64 * (i.max(1) as f64).powf((a - 1.0) / d.max(1) as f64)) as f32
}

/// Ok when `ppb` renders the scene's media: homogeneous ones (short beams: with grey σ_t);
/// otherwise an error naming the medium.
pub fn check_scene(scene: &Scene, settings: &PpbSettings) -> Result<(), String> {
    for m in &scene.media {
        match &m.kind {
            MediumKind::Heterogeneous(_) => {
                return Err(format!(
                    "integrator 'ppb' supports homogeneous media only (photon beams need the transmittance along \
                     each beam in closed form); medium '{}' is heterogeneous: render it with 'volpath'",
                    m.name
                ))
            }
            MediumKind::Homogeneous(h) => {
                let s = h.sigma_t;
                let grey = s.r == s.g && s.g == s.b;
                if settings.beam_type == BeamType::Short && !grey {
                    return Err(format!(
                        "integrator 'ppb' with beam_type = short needs a grey sigma_t (the collision probability \
                         stands in for the transmittance); medium '{}' has sigma_t ({}, {}, {}): use beam_type = long",
                        m.name, s.r, s.g, s.b
                    ));
                }
            }
        }
    }
    Ok(())
}

/// A photon beam (32 bytes): origin, length, the flux at its start, and its direction
/// (octahedral, 13 bits per coordinate: within 10⁻³ rad) packed with the number of real
/// scatterings of its light subpath before it (6 bits, saturating at 63).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    origin: [f32; 3],
    length: f32,
    power: [f32; 3],
    packed: u32,
}

const OCT_BITS: u32 = 13;
const OCT_MAX: f32 = ((1u32 << OCT_BITS) - 1) as f32;
/// Largest light-side depth a beam records exactly.
pub const MAX_BEAM_DEPTH: u32 = 63;

fn oct_encode(d: Vec3) -> (u32, u32) {
    let n = d / (d.x.abs() + d.y.abs() + d.z.abs());
    let (x, y) =
        if n.z >= 0.0 { (n.x, n.y) } else { ((1.0 - n.y.abs()) * n.x.signum(), (1.0 - n.x.abs()) * n.y.signum()) };
    let q = |v: f32| ((v.clamp(-1.0, 1.0) * 0.5 + 0.5) * OCT_MAX).round() as u32;
    (q(x), q(y))
}

fn oct_decode(qx: u32, qy: u32) -> Vec3 {
    let x = qx as f32 / OCT_MAX * 2.0 - 1.0;
    let y = qy as f32 / OCT_MAX * 2.0 - 1.0;
    let z = 1.0 - x.abs() - y.abs();
    let (x, y) = if z >= 0.0 { (x, y) } else { ((1.0 - y.abs()) * x.signum(), (1.0 - x.abs()) * y.signum()) };
    Vec3::new(x, y, z).normalize()
}

impl Beam {
    pub fn new(origin: Vec3, dir: Vec3, length: f32, power: Color, depth: u32) -> Beam {
        let (qx, qy) = oct_encode(dir);
        Beam {
            origin: origin.to_array(),
            length,
            power: [power.r, power.g, power.b],
            packed: qx | (qy << OCT_BITS) | (depth.min(MAX_BEAM_DEPTH) << (2 * OCT_BITS)),
        }
    }

    #[inline]
    pub fn origin(&self) -> Vec3 {
        Vec3::from_array(self.origin)
    }

    #[inline]
    pub fn dir(&self) -> Vec3 {
        let m = (1u32 << OCT_BITS) - 1;
        oct_decode(self.packed & m, (self.packed >> OCT_BITS) & m)
    }

    #[inline]
    pub fn length(&self) -> f32 {
        self.length
    }

    #[inline]
    pub fn power(&self) -> Color {
        Color::new(self.power[0], self.power[1], self.power[2])
    }

    /// Real scatterings of the light subpath before this beam (saturating at 63).
    #[inline]
    pub fn depth(&self) -> u32 {
        self.packed >> (2 * OCT_BITS)
    }
}

/// A surface photon: where, the normal on its arrival side, where it came from, its flux and
/// the scatterings before it.
#[derive(Clone, Copy, Debug)]
struct SurfacePhoton {
    p: Vec3,
    n: Vec3,
    wi: Vec3,
    flux: Color,
    depth: u32,
}

/// What a chunk of light subpaths left: (medium, beam) pairs and surface photons.
type LightChunk = (Vec<(u32, Beam)>, Vec<SurfacePhoton>);

/// The beams of one medium and their hierarchy. The hierarchy holds pieces of the beams
/// (a long beam's one box would meet most queries): piece `i` is `pieces[i]` = beam index
/// (26 bits) and piece number k (6 bits), covering s ∈ [k·L, min((k+1)·L, length)].
#[derive(Default)]
struct MediumBeams {
    beams: Vec<Beam>,
    piece_length: f32,
    /// Over the pieces; each primitive is stored as its piece code (beam index << PIECE_BITS
    /// | piece number, [`BoundsBvh::remap`]).
    bvh: BoundsBvh,
}

/// Bytes a BVH piece is budgeted at: 4 of code in the BVH's order and its share of the
/// 32-byte nodes (0.53–0.7 nodes a piece at ≤ 4 per leaf, measured); the build checks the
/// bytes it reached and lengthens the pieces again if they still exceed the budget.
const PIECE_BYTES: usize = 28;

impl MediumBeams {
    /// Cuts the beams into pieces `piece_factor · r_beam` long (at most [`MAX_PIECES`] a beam;
    /// 0: whole beams) and builds the hierarchy over their boxes widened by `r_beam`. Where the
    /// pieces would take the beams past [`BEAM_BYTES_BUDGET`] per million beams, the pieces are
    /// lengthened until they fit (whole beams at the least).
    fn build(&mut self, r_beam: f32, piece_factor: f32) {
        let piece_length = if piece_factor > 0.0 { piece_factor * r_beam } else { f32::INFINITY };
        let longest = self.beams.iter().map(|b| b.length()).fold(0.0f32, f32::max);
        self.piece_length = piece_length.max(longest / MAX_PIECES as f32).max(1e-6);
        let n = self.beams.len();
        let budget = beam_budget(n);
        let budget_pieces = (budget - (n * std::mem::size_of::<Beam>()) as f64) / PIECE_BYTES as f64;
        let count = |m: &MediumBeams| m.beams.iter().map(|b| m.pieces_of(b) as u64).sum::<u64>();
        let mut pieces = count(self);
        while pieces as f64 > budget_pieces.max(n as f64) && pieces > n as u64 && self.piece_length.is_finite() {
            self.piece_length *= 1.25;
            pieces = count(self);
        }
        self.beams.shrink_to_fit();
        loop {
            let mut bounds = Vec::with_capacity(pieces as usize);
            let mut codes = Vec::with_capacity(pieces as usize);
            for (i, b) in self.beams.iter().enumerate() {
                let k_max = self.pieces_of(b);
                let (o, d) = (b.origin(), b.dir());
                for k in 0..k_max {
                    let (s0, s1) = self.piece_range(b, k, k_max);
                    codes.push(((i as u32) << PIECE_BITS) | k);
                    bounds.push(beam_bounds(o + d * s0, d, s1 - s0, r_beam));
                }
            }
            self.bvh = BoundsBvh::build(&bounds);
            self.bvh.remap(|i| codes[i as usize]);
            // The estimate of the nodes' share was low: longer pieces, until the beams fit.
            let over = self.memory_bytes() as f64 > budget;
            if !(over && pieces > n as u64 && self.piece_length.is_finite()) {
                break;
            }
            self.piece_length *= 1.25;
            pieces = count(self);
        }
    }

    #[inline]
    fn pieces_of(&self, b: &Beam) -> u32 {
        ((b.length() / self.piece_length).ceil() as u32).clamp(1, MAX_PIECES)
    }

    /// [s0, s1] of piece `k` of `k_max` (the last one ends at the beam's end).
    #[inline]
    fn piece_range(&self, b: &Beam, k: u32, k_max: u32) -> (f32, f32) {
        let s0 = k as f32 * self.piece_length;
        let s1 = if k + 1 == k_max { b.length() } else { (k + 1) as f32 * self.piece_length };
        (s0, s1)
    }

    /// Bytes held: beams, pieces and the hierarchy.
    fn memory_bytes(&self) -> usize {
        self.beams.capacity() * std::mem::size_of::<Beam>() + self.bvh.memory_bytes()
    }
}

const PIECE_BITS: u32 = 6;
/// The beams of a medium with their BVH are held within this many bytes, or this many per
/// million beams above a million (64 MiB: issue 17's memory target), [`MediumBeams::build`].
pub const BEAM_BYTES_BUDGET: usize = 64 << 20;

/// Bytes the beams of one medium and their BVH may take: [`BEAM_BYTES_BUDGET`] up to a
/// million beams, that per million above.
fn beam_budget(beams: usize) -> f64 {
    BEAM_BYTES_BUDGET as f64 * (beams as f64 / 1e6).max(1.0)
}
const MAX_PIECES: u32 = 1 << PIECE_BITS;

/// What one light pass left.
#[derive(Default)]
struct LightPass {
    /// Per medium of the scene.
    media: Vec<MediumBeams>,
    photons: Vec<SurfacePhoton>,
    grid: HashGrid,
}

/// Sampler key (4th word) of camera paths; light subpaths use 0.
const EYE_KEY: u32 = 1 << 30;
/// Light subpaths per parallel chunk (the chunks' beams are concatenated in order, so a pass
/// is the same for any thread count).
const CHUNK: usize = 1024;
/// Camera paths longer than this many specular vertices continue by Russian roulette.
const EYE_RR_DEPTH: u32 = 16;

/// Renders `ppb` passes (module documentation).
pub struct PpbRenderer<'s> {
    pub scene: &'s Scene,
    pub settings: PpbSettings,
    /// (Σ r, Σ g, Σ b, passes) per pixel over the passes done.
    sums: Vec<[f64; 4]>,
    /// Global 0-based index of the next pass, and of the first one held.
    next: u32,
    first: u32,
    /// The filter the camera rays sample, with Mitsuba's border pixels.
    filter: PixelFilter,
    /// Longest of the beams and query segments that escape in an unbounded medium.
    cap: f32,
    /// Beams stored over the passes done (for reports).
    pub beams_stored: u64,
    /// Bytes of the last pass's beams and BVHs.
    pub beam_bytes: usize,
}

impl<'s> PpbRenderer<'s> {
    pub fn new(scene: &'s Scene, settings: PpbSettings) -> Result<PpbRenderer<'s>, String> {
        check_scene(scene, &settings)?;
        let pixels = scene.camera.width as usize * scene.camera.height as usize;
        let cap = 4.0 * (scene.radius + (scene.camera.position() - scene.center).length()) + 1.0;
        Ok(PpbRenderer {
            scene,
            settings,
            sums: vec![[0.0; 4]; pixels],
            next: 0,
            first: 0,
            filter: PixelFilter::new(scene.filter, scene.camera.width, scene.camera.height),
            cap,
            beams_stored: 0,
            beam_bytes: 0,
        })
    }

    /// The next pass is global pass `first` (0-based); the sums hold only the passes from here.
    pub fn start_at(&mut self, first: u32) {
        self.first = first;
        self.next = first;
        self.sums.iter_mut().for_each(|s| *s = [0.0; 4]);
    }

    pub fn first_pass(&self) -> u32 {
        self.first
    }

    pub fn passes_done(&self) -> u32 {
        self.next - self.first
    }

    pub fn sums(&self) -> &[[f64; 4]] {
        &self.sums
    }

    fn max_depth(&self) -> u32 {
        if self.settings.max_depth < 0 {
            u32::MAX
        } else {
            self.settings.max_depth as u32
        }
    }

    /// Renders the next pass with streams keyed on `seed`.
    pub fn pass(&mut self, seed: u64) {
        let pass = self.next;
        let (r_beam, r_surface) = self.settings.radii(self.scene, pass + 1);
        let light = self.light_pass(seed, pass, r_beam, r_surface);
        self.beams_stored += light.media.iter().map(|m| m.beams.len() as u64).sum::<u64>();
        self.beam_bytes = light.media.iter().map(MediumBeams::memory_bytes).sum();
        let scene = self.scene;
        let w = scene.camera.width;
        let filter = &self.filter;
        let eye = Eye { renderer: self, light: &light, r_beam, r_surface };
        let images: Vec<Color> = (0..self.sums.len())
            .into_par_iter()
            .map(|pixel| {
                let mut sampler = Sampler::new(seed, pass, pixel as u32, EYE_KEY);
                let (x, y) = (pixel as u32 % w, pixel as u32 / w);
                let (pos, weight) = filter.sample(x, y, sampler.next_2d());
                if weight == 0.0 {
                    // Outside the image (`film::BorderCorrection`): the sample measures nothing.
                    return Color::BLACK;
                }
                let ray = scene.camera.generate_ray(pos, sampler.next_2d());
                let l = eye.radiance(ray.o, ray.d, ray.tmax, weight, &mut sampler);
                if l.is_valid() {
                    l
                } else {
                    Color::BLACK
                }
            })
            .collect();
        for (s, l) in self.sums.iter_mut().zip(&images) {
            s[0] += l.r as f64;
            s[1] += l.g as f64;
            s[2] += l.b as f64;
            s[3] += 1.0;
        }
        self.next += 1;
    }

    /// Traces the pass's light subpaths and builds the beam hierarchies and the photon grid.
    fn light_pass(&self, seed: u64, pass: u32, r_beam: f32, r_surface: f32) -> LightPass {
        let scene = self.scene;
        let n = self.settings.photons_per_pass;
        let max_depth = self.max_depth();
        let chunks: Vec<LightChunk> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut beams = Vec::new();
                let mut photons = Vec::new();
                for j in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    self.trace_light(seed, pass, j as u32, n, max_depth, &mut beams, &mut photons);
                }
                (beams, photons)
            })
            .collect();
        let mut out =
            LightPass { media: (0..scene.media.len()).map(|_| MediumBeams::default()).collect(), ..Default::default() };
        for (beams, photons) in chunks {
            for (m, b) in beams {
                // Piece indices hold 26 bits of beam index.
                let list = &mut out.media[m as usize].beams;
                if list.len() < (1 << (32 - PIECE_BITS)) {
                    list.push(b);
                }
            }
            out.photons.extend(photons);
        }
        for m in &mut out.media {
            m.build(r_beam, self.settings.piece_factor);
        }
        out.grid.build_from(&out.photons, |p| p.p, (2.0 * r_surface).max(1e-6 * scene.radius));
        let mut sorted = Vec::new();
        out.grid.gather(&out.photons, &mut sorted);
        out.photons = sorted;
        out
    }

    /// Light subpath `j` of the pass: beams from its medium segments, photons at its
    /// non-specular surface hits after the first scattering.
    #[allow(clippy::too_many_arguments)]
    fn trace_light(
        &self,
        seed: u64,
        pass: u32,
        j: u32,
        paths: usize,
        max_depth: u32,
        beams: &mut Vec<(u32, Beam)>,
        photons: &mut Vec<SurfacePhoton>,
    ) {
        // A beam or photon after l scatterings counts in paths of ≥ l + 2 scatterings' depth:
        // the light side keeps l ≤ max_depth − 2.
        if max_depth < 2 {
            return;
        }
        let scene = self.scene;
        let mut sampler = Sampler::new(seed, pass, j, 0);
        let Some(rec) = sample_emission(scene, &mut sampler) else { return };
        let flux = rec.flux / paths as f32;
        if !flux.is_valid() || flux.is_black() {
            return;
        }
        let settings = WalkSettings {
            mode: TransportMode::Importance,
            max_scatter_length: (max_depth - 1).min(MAX_BOUNCES),
            rr_depth: self.settings.rr_depth.max(1) as u32,
            mis: false,
            roulette: Roulette::Albedo,
            null_is_vertex: false,
        };
        let mut state = SubpathState { medium: rec.medium, ..SubpathState::new(rec.ray.o, rec.ray.d, flux) };
        let long = self.settings.beam_type == BeamType::Long;
        // With single scattering by NEE the beams straight from a light are never gathered:
        // they are not stored either (a smaller BVH, faster queries).
        let min_depth = u32::from(self.settings.single_scatter == SingleScatter::Nee);
        let cap = self.cap;
        let threshold = self.settings.specular_threshold;
        walk(
            scene,
            &settings,
            &MisConsts::NONE,
            &mut state,
            &mut sampler,
            |seg, st| {
                let Some(m) = seg.medium else { return };
                let len = if long { seg.t_surface } else { seg.t_collision }.min(cap);
                if len > 0.0 && st.path_length > min_depth && seg.throughput.is_valid() && !seg.throughput.is_black() {
                    beams.push((m, Beam::new(seg.origin, seg.dir, len, seg.throughput, st.path_length - 1)));
                }
            },
            |v, st, _| {
                if let Vertex::Surface(sv) = v {
                    let si = sv.si;
                    if st.path_length >= 2 && !matches!(sv.bsdf, Bsdf::Null(_)) && !is_specular(sv.bsdf, threshold) {
                        let n = if si.wi.z >= 0.0 { si.ns() } else { -si.ns() };
                        photons.push(SurfacePhoton {
                            p: si.p,
                            n,
                            wi: -st.dir,
                            flux: st.throughput,
                            depth: st.path_length - 1,
                        });
                    }
                }
                Visit::Continue
            },
        );
    }
}

/// The camera side of one pass.
struct Eye<'a, 's> {
    renderer: &'a PpbRenderer<'s>,
    light: &'a LightPass,
    r_beam: f32,
    r_surface: f32,
}

impl Eye<'_, '_> {
    /// Radiance along the camera ray (o, d) up to `tmax`, times `weight` (module
    /// documentation, step 2).
    fn radiance(&self, mut o: Vec3, mut d: Vec3, mut tmax: f32, weight: f32, sampler: &mut Sampler) -> Color {
        let r = self.renderer;
        let scene = r.scene;
        let max_depth = r.max_depth();
        let hide = r.settings.hide_emitters;
        let mut medium = scene.camera_medium;
        let mut beta = Color::splat(weight);
        let beta0 = weight.max(1e-30);
        // Real scatterings (specular vertices) so far.
        let mut c = 0u32;
        let mut l = Color::BLACK;
        if max_depth == 0 {
            return l;
        }
        for _ in 0..MAX_BOUNCES {
            let hit = scene.intersect(&crate::geometry::Ray::with_tmax(o, d, tmax));
            let t_surface = hit.as_ref().map_or(tmax, |si| si.t);
            if let Some(m) = medium {
                let MediumKind::Homogeneous(h) = &scene.media[m as usize].kind else { return Color::BLACK };
                let t_query = t_surface.min(r.cap);
                // A query beam only where a beam may still count (≥ 1 scattering of room).
                if c + 1 < max_depth {
                    l += beta * self.beam_estimate(m, o, d, t_query, max_depth - c - 2);
                    if r.settings.single_scatter == SingleScatter::Nee {
                        l += beta * single_scatter(scene, m, o, d, t_query, sampler);
                    }
                }
                beta *= h.transmittance(t_surface);
                if beta.is_black() {
                    return l;
                }
            }
            let Some(si) = hit else {
                if !(hide && c == 0) {
                    for &li in &scene.infinite_lights {
                        l += beta * scene.lights[li as usize].radiance_infinite(d);
                    }
                }
                return l;
            };
            let shape = &scene.shapes[si.shape as usize];
            if let Some(light) = shape.light.filter(|_| !(hide && c == 0)) {
                l += beta * scene.lights[light as usize].radiance_area(si.ng, &si, -d);
            }
            let bsdf = &scene.bsdfs[shape.bsdf as usize];
            if matches!(bsdf, Bsdf::Null(_)) {
                medium = shape.target_medium(si.winding_normal(), d, medium);
                let next = crate::scene::Scene::spawn_ray(&si, d);
                o = next.o;
                tmax = if tmax.is_finite() { (tmax - si.t).max(0.0) } else { tmax };
                continue;
            }
            if c + 1 >= max_depth {
                return l;
            }
            if !is_specular(bsdf, r.settings.specular_threshold) {
                l += beta * self.surface_estimate(&si, bsdf, medium, max_depth - c - 2, sampler);
                return l;
            }
            let Some(bs) = bsdf.sample(TransportMode::Radiance, &si, sampler.next_1d(), sampler.next_2d()) else {
                return l;
            };
            beta *= bs.weight;
            if !bs.flags.contains(BsdfFlags::NULL) {
                c += 1;
            }
            medium = shape.target_medium(si.winding_normal(), bs.wo, medium);
            let next = crate::scene::Scene::spawn_ray(&si, bs.wo);
            o = next.o;
            d = bs.wo;
            tmax = f32::INFINITY;
            if c > EYE_RR_DEPTH {
                let q = (beta.max_component() / beta0).min(0.95);
                if !(sampler.next_1d() < q) {
                    return l;
                }
                beta /= q;
            }
            if beta.is_black() || !beta.is_valid() {
                return l;
            }
        }
        l
    }

    /// Σ over the beams of medium `m` met by the query segment (o, d, [0, t_max]) of
    /// Jarosz et al. 2011's eq. 26 (module documentation), beams of at most `max_light_depth`
    /// light-side scatterings.
    fn beam_estimate(&self, m: u32, o: Vec3, d: Vec3, t_max: f32, max_light_depth: u32) -> Color {
        let r = self.renderer;
        let medium = &r.scene.media[m as usize];
        let MediumKind::Homogeneous(h) = &medium.kind else { return Color::BLACK };
        let Some(mb) = self.light.media.get(m as usize) else { return Color::BLACK };
        let long = r.settings.beam_type == BeamType::Long;
        // Beams straight from a light are single scattering, which NEE counts instead.
        let min_light_depth = u32::from(r.settings.single_scatter == SingleScatter::Nee);
        let radius = self.r_beam;
        let kernel = r.settings.kernel;
        let scale = r.settings.kernel_scale;
        let mut sum = Color::BLACK;
        mb.bvh.for_each_on_segment(o, d, t_max, |i| {
            let piece = i;
            let b = &mb.beams[(piece >> PIECE_BITS) as usize];
            if b.depth() > max_light_depth || b.depth() < min_light_depth {
                return;
            }
            let bd = b.dir();
            // The piece's part of the beam.
            let (s0, s1) = mb.piece_range(b, piece & (MAX_PIECES - 1), mb.pieces_of(b));
            let Some(mut hit) = beam_on_segment(b.origin() + bd * s0, bd, s1 - s0, radius, o, d, t_max) else { return };
            hit.t_beam += s0;
            let k = scale * kernel.weight_1d(hit.distance, radius) / hit.sin_theta;
            let f = medium.phase.eval(-d, -bd);
            let t_beam = if long { h.transmittance(hit.t_beam) } else { Color::WHITE };
            sum += b.power() * h.transmittance(hit.t_query) * t_beam * (k * f);
        });
        sum * h.sigma_s
    }

    /// Next-event estimation plus the surface photons within r_s at the camera path's first
    /// non-specular vertex (photons of at most `max_light_depth` scatterings).
    fn surface_estimate(
        &self,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        medium: Option<u32>,
        max_light_depth: u32,
        sampler: &mut Sampler,
    ) -> Color {
        let scene = self.renderer.scene;
        let mut l = next_event_in(scene, NeeOrigin::Surface(si), medium, LightStrategy::Native, sampler, |ls| {
            let pdf = ls.pdf();
            if !(pdf > 0.0) {
                return Color::BLACK;
            }
            bsdf.eval(TransportMode::Radiance, si, ls.wi) * ls.radiance / pdf
        });
        if max_light_depth == 0 || self.light.photons.is_empty() {
            // Photons have ≥ 1 light-side scattering.
            return l;
        }
        let n = if si.wi.z >= 0.0 { si.ns() } else { -si.ns() };
        let two_sided = bsdf.flags().intersects(BsdfFlags::TRANSMISSION);
        let cos_min = EstimateSettings::default().normal_cos_min;
        let r = self.r_surface;
        let mut sum = Color::BLACK;
        self.light.grid.for_each_slot_within(si.p, r, |slot, _| {
            let Some(p) = self.light.photons.get(slot as usize) else { return };
            if p.depth > max_light_depth {
                return;
            }
            let c = p.n.dot(n);
            if !((if two_sided { c.abs() } else { c }) > cos_min) {
                return;
            }
            let cos = si.to_local(p.wi).z.abs();
            if cos > 1e-4 {
                // Jensen 2001, eq. 7.6: f_r without the cosine eval includes.
                sum += bsdf.eval(TransportMode::Radiance, si, p.wi) * p.flux / cos;
            }
        });
        l += sum * (1.0 / (std::f32::consts::PI * r * r));
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::warp::square_to_uniform_sphere;

    #[test]
    fn beams_are_32_bytes_and_keep_their_direction_and_depth() {
        assert_eq!(std::mem::size_of::<Beam>(), 32);
        let mut s = Sampler::from_seed(3, 4);
        for i in 0..10_000u32 {
            let d = square_to_uniform_sphere(s.next_2d());
            let b = Beam::new(Vec3::new(1.0, 2.0, 3.0), d, 2.5, Color::new(0.1, 0.2, 0.3), i % 80);
            assert!(b.dir().angle_between(d) < 1e-3, "{d:?} → {:?}", b.dir());
            assert_eq!(b.depth(), (i % 80).min(MAX_BEAM_DEPTH));
            assert_eq!(b.origin(), Vec3::new(1.0, 2.0, 3.0));
            assert_eq!(b.power(), Color::new(0.1, 0.2, 0.3));
        }
        for d in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
            assert!(Beam::new(Vec3::ZERO, d, 1.0, Color::WHITE, 0).dir().angle_between(d) < 1e-3);
        }
    }

    /// Beams of fog_caustic's sizes (up to 3 m in a 5 m box) at its 256² radius. A million
    /// with the hierarchy over whole beams (`piece_factor` 0): beams and BVH within 64 MiB;
    /// 100 000 with the default pieces (16 radii): their bytes per beam.
    #[test]
    fn a_million_beams_fit_in_64_mib() {
        let beams = |n: usize| {
            let mut s = Sampler::from_seed(9, 2);
            let beams: Vec<Beam> = (0..n)
                .map(|_| {
                    let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 5.0;
                    Beam::new(o, square_to_uniform_sphere(s.next_2d()), 3.0 * s.next_1d(), Color::WHITE, 0)
                })
                .collect();
            MediumBeams { beams, ..Default::default() }
        };
        let mut m = beams(1_000_000);
        m.build(0.03, 0.0);
        let bytes = m.memory_bytes();
        println!("1M whole beams: {:.1} MiB ({:.1} bytes a beam)", bytes as f64 / (1 << 20) as f64, bytes as f64 / 1e6);
        assert!(bytes <= 64 << 20, "{bytes} bytes");
        // The default pieces (16 radii: 3.1 a beam here) would take ≈ 100 bytes a beam; the
        // budget lengthens them.
        m.build(0.03, PpbSettings::default().piece_factor);
        let bytes = m.memory_bytes();
        println!(
            "1M beams, default pieces: {:.1} MiB ({:.1} bytes a beam, {:.2} pieces a beam, pieces {:.1} radii long)",
            bytes as f64 / (1 << 20) as f64,
            bytes as f64 / 1e6,
            m.bvh.len() as f64 / 1e6,
            m.piece_length / 0.03
        );
        assert!(bytes <= 64 << 20, "{bytes} bytes");
        assert!(m.bvh.len() > 1_100_000, "the budget left {} pieces", m.bvh.len());
        // Under the budget (100 000 beams: ≈ 10 MiB) the pieces are the default ones.
        let mut m = beams(100_000);
        m.build(0.03, PpbSettings::default().piece_factor);
        println!("100 000 beams, default pieces: {:.1} bytes a beam", m.memory_bytes() as f64 / 1e5);
        assert!((m.piece_length - 16.0 * 0.03).abs() < 1e-6, "{}", m.piece_length);
    }

    #[test]
    fn radii_follow_the_schedules_of_their_dimension() {
        let (b1, s1) = (radius_schedule(0.1, 0.5, 1, 1), radius_schedule(0.2, 0.5, 1, 2));
        assert_eq!((b1, s1), (0.1, 0.2));
        let (b16, s16) = (radius_schedule(0.1, 0.5, 16, 1), radius_schedule(0.2, 0.5, 16, 2));
        // r_16 = r_1 · 16^(−1/2) for beams (d = 1), 16^(−1/4) for surfaces (d = 2).
        assert!((b16 - 0.025).abs() < 1e-6 && (s16 - 0.1).abs() < 1e-6, "{b16} {s16}");
    }
}
