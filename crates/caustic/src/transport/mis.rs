//! The recursive MIS quantities of vertex connection and merging (Georgiev, Křivánek,
//! Davidovič, Slusallek 2012, and the technical report "Implementing vertex connection and
//! merging", Georgiev 2012: equation numbers below are the report's). Every function is a
//! pure function of densities, so `tests/mis_weights.rs` can check on explicit paths that the
//! weights of all techniques sampling a path sum to one.
//!
//! Notation: p→ / p← are forward / reverse solid-angle BSDF densities, "A" marks densities
//! converted to area measure, N_L the light subpaths per iteration.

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
}

impl MisConsts {
    /// For walks that carry no bidirectional MIS quantities (`WalkSettings::mis == false`).
    pub const NONE: MisConsts = MisConsts { power: 2.0, vm_weight: 0.0, vc_weight: 0.0, light_paths: 1.0 };

    /// `merge_radius` and N_L give η_VCM = π r² N_L (eq. 11 / report eq. 20).
    pub fn new(power: f32, use_vc: bool, use_vm: bool, merge_radius: f32, light_paths: f32) -> MisConsts {
        let eta = std::f32::consts::PI * merge_radius * merge_radius * light_paths;
        let mut c = MisConsts { power, vm_weight: 0.0, vc_weight: 0.0, light_paths };
        if use_vm {
            c.vm_weight = c.mis(eta);
        }
        if use_vc && eta > 0.0 {
            c.vc_weight = c.mis(1.0 / eta);
        }
        c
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
    let w_light = c.mis(cam_pdf_a) * (c.vm_weight + light.d_vcm + light.d_vc * c.mis(light_rev));
    let w_camera = c.mis(light_pdf_a) * (c.vm_weight + cam.d_vcm + cam.d_vc * c.mis(cam_rev));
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
