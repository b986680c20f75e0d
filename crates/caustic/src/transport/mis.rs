//! The recursive MIS quantities of vertex connection and merging (Georgiev, Křivánek,
//! Davidovič, Slusallek 2012, and the technical report "Implementing vertex connection and
//! merging", Georgiev 2012: equation numbers below are the report's). Every function is a
//! pure function of densities, so `tests/mis_weights.rs` can check on explicit paths that the
//! weights of all techniques sampling a path sum to one.
//!
//! Notation: p→ / p← are forward / reverse solid-angle BSDF densities, "A" marks densities
//! converted to area measure, N_L the light subpaths per iteration.
//!
//! # Per-vertex merge radii (issue 18)
//!
//! With one radius per iteration every merge has η_VCM = π r² N_L (eq. 11) and SmallVCM's
//! dVM is dVC / η (with connections on: both recursions agree once dVM starts at dVC·η⁻¹).
//! When the merge at vertex x_j has its own radius r_j, η_j = π r_j² N_L, the techniques'
//! densities of a path x_0 (camera) … x_k (light) become (VC_j: camera subpath x_0..x_j
//! joined to the light subpath x_{j+1}..x_k; VM_j: merged at x_j)
//!
//! p(VM_j) = η_j · p_L(x_j) · p(VC_j),  p(VC_{j−1}) / p(VC_j) = p_L(x_j) / p_E(x_j),
//!
//! (p_E, p_L the area densities with which the camera and the light subpath sample x_j), so
//! a technique's weight needs η_j of *every* interior vertex, each taken as the merge at x_j
//! would take it, from either subpath. Which quantities depend on η (β the heuristic's power,
//! every term below raised to it as the code does):
//! * dVC carries Σ over merges at vertices already passed: at the scatter at x_j the term
//!   `vm_weight` is mis(η_j) of that vertex ([`on_scatter_at`], `here`).
//! * dVM is kept normalised to the iteration's global η_g (so that nothing needs the radius of
//!   the *next* vertex, which is not known at the scatter): dVM = dVC / mis(η_g). Its "+1"
//!   (the merge at x_j relative to a merge with η_g) becomes ρ_j = mis(η_j / η_g); its
//!   dVCM·vc_weight term keeps 1/mis(η_g).
//! * At the technique's own vertex x_i: NEE and the camera side of a connection use
//!   mis(η_i) of the camera vertex, the light side of a connection mis(η_{i+1}) of the light
//!   vertex, a connection to the camera mis(η_1) of the light vertex ([`weight_connect_at`],
//!   [`weight_camera_connect`] with [`MisConsts::with_merge_radius`]); a merge at x_i uses
//!   1/mis(η_i) for both dVCM terms and rescales both dVMs by mis(η_g / η_i)
//!   ([`weight_merge_at`]), and its kernel is 1/(π r_i² N_L).
//!
//! `tests/mis_weights.rs` checks that with an independent random radius at every vertex the
//! weights still sum to one, and that they do not when one side keeps the global η.
//!
//! Which radii can be per-vertex *exactly*: η_j must be the same number for every technique,
//! whichever subpath sampled x_j. A light subpath cannot know a radius that depends on the
//! camera path up to x_j (a ray differential's footprint does). The bidirectional family
//! therefore gives its own radius r_fp(x) = clamp(s · w(x)) · i^((α−1)/2) only to the vertex
//! where every earlier scattering of the camera side was delta, x_m (the visible point of
//! SPPM; `integrator::vcm`), with w(x) the pixel footprint of the camera's ray differential
//! carried through that delta chain, and the global radius to every other vertex. That rule
//! is known to both sides: for any technique that joins at a non-delta x_i (i ≥ 1), every
//! vertex beyond x_i follows a non-delta scattering and takes r_g; the camera subpath knows
//! whether it is still in its delta chain; and the one light-side vertex that can be x_m is
//! x_1 of a connection to the camera (t = 1), whose footprint is the camera differential at
//! its film position. x_m is SPPM's visible point, where pbrt-v4's `SPPMIntegrator` keeps
//! its per-pixel radius (`SPPMPixel::radius`) and Mitsuba 0.6's `sppm` its per-gather-point
//! radius; neither renderer has VCM (Mitsuba 3 has neither), and SmallVCM's `VertexCM` has
//! one radius per iteration, so the MIS bookkeeping above is this crate's own.

use super::SubpathState;

/// Constants of one iteration's MIS.
#[derive(Clone, Copy, Debug)]
pub struct MisConsts {
    /// 2 for the power heuristic, 1 for the balance heuristic.
    pub power: f32,
    /// mis(η_VCM) when merging is on, else 0 (the report's `mMisVmWeightFactor`).
    pub vm_weight: f32,
    /// mis(1/η_VCM) when connecting is on, else 0 (`mMisVcWeightFactor`).
    pub vc_weight: f32,
    /// N_L.
    pub light_paths: f32,
    /// Whether connections / merging are on (what [`MisConsts::with_merge_radius`] keeps).
    pub use_vc: bool,
    pub use_vm: bool,
}

impl MisConsts {
    /// For walks that carry no bidirectional MIS quantities (`WalkSettings::mis == false`).
    pub const NONE: MisConsts =
        MisConsts { power: 2.0, vm_weight: 0.0, vc_weight: 0.0, light_paths: 1.0, use_vc: false, use_vm: false };

    /// `merge_radius` and N_L give η_VCM = π r² N_L (eq. 11 / report eq. 20).
    pub fn new(power: f32, use_vc: bool, use_vm: bool, merge_radius: f32, light_paths: f32) -> MisConsts {
        let eta = std::f32::consts::PI * merge_radius * merge_radius * light_paths;
        let mut c = MisConsts { power, vm_weight: 0.0, vc_weight: 0.0, light_paths, use_vc, use_vm };
        if use_vm {
            c.vm_weight = c.mis(eta);
        }
        if use_vc && eta > 0.0 {
            c.vc_weight = c.mis(1.0 / eta);
        }
        c
    }

    /// The constants of a merge with radius `r` instead of the iteration's (a vertex with its
    /// own radius, module documentation): vm_weight = mis(π r² N_L), vc_weight its inverse.
    pub fn with_merge_radius(&self, r: f32) -> MisConsts {
        MisConsts::new(self.power, self.use_vc, self.use_vm, r, self.light_paths)
    }

    /// The heuristic's power: x^β.
    #[inline]
    pub fn mis(&self, x: f32) -> f32 {
        if self.power == 2.0 {
            x * x
        } else if self.power == 1.0 {
            x
        } else {
            x.powf(self.power)
        }
    }
}

/// A light subpath's quantities at its first vertex on the light (eqs. 31–33):
/// dVCM = p_direct,A / p_emit, dVC = cos / p_emit (0 for delta lights, and no cosine for
/// lights at infinity), dVM = dVC · vc_weight. Densities include the light-selection pmf.
#[inline]
pub fn light_start(
    emission_pdf_w: f32,
    direct_pdf_a: f32,
    cos_light: f32,
    delta: bool,
    c: &MisConsts,
) -> (f32, f32, f32) {
    let d_vcm = c.mis(direct_pdf_a / emission_pdf_w);
    let d_vc = if delta { 0.0 } else { c.mis(cos_light / emission_pdf_w) };
    (d_vcm, d_vc, d_vc * c.vc_weight)
}

/// A camera subpath's quantities at the camera (eqs. 44–46): dVCM = N_L / p_camera,W,
/// dVC = dVM = 0.
#[inline]
pub fn camera_start(camera_pdf_w: f32, c: &MisConsts) -> (f32, f32, f32) {
    (c.mis(c.light_paths / camera_pdf_w), 0.0, 0.0)
}

/// The distance-sampling densities of one segment, the factors media add to the solid-angle
/// densities when they are converted to the measure of a vertex (Křivánek et al. 2014, §5):
/// `fwd` of the segment's end as the walk reached it (σ_t·T at a medium collision, T when a
/// surface is reached through a medium), `rev` of its start as a walk in the opposite
/// direction would reach it. Both are 1 in vacuum ([`DistanceDensity::VACUUM`]), so today
/// they change no bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DistanceDensity {
    pub fwd: f32,
    pub rev: f32,
}

impl DistanceDensity {
    /// A segment through vacuum.
    pub const VACUUM: DistanceDensity = DistanceDensity { fwd: 1.0, rev: 1.0 };
}

/// Brings the quantities across a segment to its end vertex: dVCM ·= d² (except for the
/// first segment of a light path from a light at infinity), all three /= |cos| at the hit
/// times the forward distance density, and dVC, dVM (whose last update carried the start
/// vertex's reverse density, eqs. 35–38) ·= the reverse distance density.
#[inline]
pub fn on_hit(state: &mut SubpathState, dist2: f32, cos_in: f32, dist: DistanceDensity, c: &MisConsts) {
    if state.path_length > 1 || state.is_finite_light {
        state.d_vcm *= c.mis(dist2);
    }
    let inv = 1.0 / c.mis(cos_in * dist.fwd);
    let rev = c.mis(dist.rev);
    state.d_vcm *= inv;
    state.d_vc *= inv * rev;
    state.d_vm *= inv * rev;
}

/// Carries the quantities across a scattering at the current vertex into direction ω_o
/// (eqs. 34–38): with p→ the density of ω_o and p← that of the reverse direction,
/// dVC' = cos_o/p→ · (dVC·p← + dVCM + vm_weight), dVM' = cos_o/p→ · (dVM·p← + dVCM·vc_weight + 1),
/// dVCM' = 1/p→. A delta lobe cannot be connected to or merged at: dVCM' = 0 and the other
/// two only take the cosine (p→ = p← cancel).
#[inline]
pub fn on_scatter(state: &mut SubpathState, cos_out: f32, pdf_fwd: f32, pdf_rev: f32, specular: bool, c: &MisConsts) {
    if specular {
        state.d_vcm = 0.0;
        let m = c.mis(cos_out);
        state.d_vc *= m;
        state.d_vm *= m;
    } else {
        let f = c.mis(cos_out / pdf_fwd);
        let rev = c.mis(pdf_rev);
        let d_vc = f * (state.d_vc * rev + state.d_vcm + c.vm_weight);
        let d_vm = f * (state.d_vm * rev + state.d_vcm * c.vc_weight + 1.0);
        state.d_vc = d_vc;
        state.d_vm = d_vm;
        state.d_vcm = c.mis(1.0 / pdf_fwd);
    }
}

/// [`on_scatter`] at a vertex with its own merge radius (module documentation): `here` holds
/// mis(η_j) of this vertex ([`MisConsts::with_merge_radius`]), `c` the iteration's. dVC' =
/// cos_o/p→ · (dVC·p← + dVCM + mis(η_j)); dVM (normalised to η_g) gets ρ_j = mis(η_j/η_g)
/// in place of 1. With `here` = `c` this is [`on_scatter`] to the bit.
#[inline]
pub fn on_scatter_at(
    state: &mut SubpathState,
    cos_out: f32,
    pdf_fwd: f32,
    pdf_rev: f32,
    specular: bool,
    here: &MisConsts,
    c: &MisConsts,
) {
    if specular {
        on_scatter(state, cos_out, pdf_fwd, pdf_rev, true, c);
        return;
    }
    let rho = if c.vm_weight > 0.0 { here.vm_weight / c.vm_weight } else { 1.0 };
    let f = c.mis(cos_out / pdf_fwd);
    let rev = c.mis(pdf_rev);
    let d_vc = f * (state.d_vc * rev + state.d_vcm + here.vm_weight);
    let d_vm = f * (state.d_vm * rev + state.d_vcm * c.vc_weight + rho);
    state.d_vc = d_vc;
    state.d_vm = d_vm;
    state.d_vcm = c.mis(1.0 / pdf_fwd);
}

/// Weight of a camera subpath that hits an emitter (s = 0; eq. 41 of the report's light
/// side mirrored): 1 / (1 + mis(p_direct,A)·dVCM + mis(p_emit,W)·dVC). Densities include the
/// light-selection pmf.
#[inline]
pub fn weight_hit_light(cam: &SubpathState, direct_pdf_a: f32, emission_pdf_w: f32, c: &MisConsts) -> f32 {
    let w_camera = c.mis(direct_pdf_a) * cam.d_vcm + c.mis(emission_pdf_w) * cam.d_vc;
    1.0 / (1.0 + w_camera)
}

/// Weight of next-event estimation from a camera vertex (s = 1; eqs. 39–40 of the report's
/// camera side): light side mis(p→_bsdf / p_direct,W) (0 for delta lights), camera side
/// mis(p_emit,W · cos_cam / (p_direct,W · cos_light)) · (vm_weight + dVCM + dVC · mis(p←)).
/// `direct_pdf_w` includes the light-selection pmf, as does `emission_pdf_w`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn weight_nee(
    cam: &SubpathState,
    bsdf_fwd: f32,
    bsdf_rev: f32,
    direct_pdf_w: f32,
    emission_pdf_w: f32,
    cos_cam: f32,
    cos_light: f32,
    delta_light: bool,
    c: &MisConsts,
) -> f32 {
    let w_light = if delta_light { 0.0 } else { c.mis(bsdf_fwd / direct_pdf_w) };
    let w_camera = c.mis(emission_pdf_w * cos_cam / (direct_pdf_w * cos_light))
        * (c.vm_weight + cam.d_vcm + cam.d_vc * c.mis(bsdf_rev));
    1.0 / (w_light + 1.0 + w_camera)
}

/// Weight of connecting a camera vertex to a light vertex (eq. 40): with the camera BSDF's
/// density of the connection converted to area at the light vertex (p_cam,A) and vice
/// versa, light side mis(p_cam,A)·(vm_weight + dVCM_L + dVC_L·mis(p←_L)), camera side
/// mis(p_light,A)·(vm_weight + dVCM_E + dVC_E·mis(p←_E)).
#[inline]
pub fn weight_connect(
    cam: &SubpathState,
    light: &VertexMis,
    cam_pdf_a: f32,
    cam_rev: f32,
    light_pdf_a: f32,
    light_rev: f32,
    c: &MisConsts,
) -> f32 {
    // One radius at both ends: the same arithmetic, operation for operation.
    weight_connect_at(cam, light, cam_pdf_a, cam_rev, light_pdf_a, light_rev, c, c)
}

/// [`weight_connect`] with a merge radius of its own at each end (module documentation):
/// `cam_c` is the camera vertex's, `light_c` the light vertex's ([`MisConsts::with_merge_radius`]).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn weight_connect_at(
    cam: &SubpathState,
    light: &VertexMis,
    cam_pdf_a: f32,
    cam_rev: f32,
    light_pdf_a: f32,
    light_rev: f32,
    cam_c: &MisConsts,
    light_c: &MisConsts,
) -> f32 {
    let c = cam_c;
    let w_light = c.mis(cam_pdf_a) * (light_c.vm_weight + light.d_vcm + light.d_vc * c.mis(light_rev));
    let w_camera = c.mis(light_pdf_a) * (cam_c.vm_weight + cam.d_vcm + cam.d_vc * c.mis(cam_rev));
    1.0 / (w_light + 1.0 + w_camera)
}

/// Weight of connecting a light vertex to the camera (t = 1; eq. 46 mirrored):
/// 1 / (1 + mis(p_camera,A / N_L) · (vm_weight + dVCM_L + dVC_L · mis(p←_L))).
#[inline]
pub fn weight_camera_connect(light: &VertexMis, camera_pdf_a: f32, light_rev: f32, c: &MisConsts) -> f32 {
    let w_light = c.mis(camera_pdf_a / c.light_paths) * (c.vm_weight + light.d_vcm + light.d_vc * c.mis(light_rev));
    1.0 / (1.0 + w_light)
}

/// Weight of merging a camera vertex with a light vertex (eqs. 42–43): light side
/// dVCM_L·vc_weight + dVM_L·mis(p→_E), camera side dVCM_E·vc_weight + dVM_E·mis(p←_E),
/// where p→_E is the camera BSDF's density of the light vertex's incoming direction and
/// p←_E that of the camera direction from it.
#[inline]
pub fn weight_merge(cam: &SubpathState, light: &VertexMis, cam_fwd: f32, cam_rev: f32, c: &MisConsts) -> f32 {
    let w_light = light.d_vcm * c.vc_weight + light.d_vm * c.mis(cam_fwd);
    let w_camera = cam.d_vcm * c.vc_weight + cam.d_vm * c.mis(cam_rev);
    1.0 / (w_light + 1.0 + w_camera)
}

/// [`weight_merge`] at a camera vertex with its own radius (module documentation): `here`
/// holds the vertex's mis(η_i) ([`MisConsts::with_merge_radius`]), `c` the iteration's, to
/// which both subpaths' dVM are normalised: light side dVCM_L/mis(η_i) +
/// dVM_L·mis(p→_E)·mis(η_g/η_i), camera side dVCM_E/mis(η_i) + dVM_E·mis(p←_E)·mis(η_g/η_i).
#[inline]
pub fn weight_merge_at(
    cam: &SubpathState,
    light: &VertexMis,
    cam_fwd: f32,
    cam_rev: f32,
    here: &MisConsts,
    c: &MisConsts,
) -> f32 {
    let s = c.vm_weight / here.vm_weight;
    let w_light = light.d_vcm * here.vc_weight + light.d_vm * c.mis(cam_fwd) * s;
    let w_camera = cam.d_vcm * here.vc_weight + cam.d_vm * c.mis(cam_rev) * s;
    1.0 / (w_light + 1.0 + w_camera)
}

/// The MIS quantities stored with a light vertex.
#[derive(Clone, Copy, Debug, Default)]
pub struct VertexMis {
    pub d_vcm: f32,
    pub d_vc: f32,
    pub d_vm: f32,
}

impl From<&SubpathState> for VertexMis {
    #[inline]
    fn from(s: &SubpathState) -> VertexMis {
        VertexMis { d_vcm: s.d_vcm, d_vc: s.d_vc, d_vm: s.d_vm }
    }
}

/// Solid-angle density at one end of a segment converted to area density at the other:
/// p_W · |cos at the far end| / d².
#[inline]
pub fn pdf_w_to_a(pdf_w: f32, dist2: f32, cos_far: f32) -> f32 {
    pdf_w * cos_far / dist2
}
