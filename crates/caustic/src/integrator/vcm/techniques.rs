//! The techniques at a camera vertex of the bidirectional family (module documentation of
//! [`super`]): emission found by the camera walk (s = 0), next-event estimation (s = 1),
//! connection to the light subpath's vertices (s ≥ 2) and vertex merging, each weighted by the
//! equations of Georgiev 2012's technical report named at its function.

use super::{BidirMode, Ctx, LightVertex, MergeRecord};
use crate::bsdf::{Bsdf, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{prefetch, Color, Sampler, INV_PI};
use crate::transport::emission::escaped_pdfs;
use crate::transport::mis::{self, MisConsts, VertexMis};
use crate::transport::{geo_cos, next_event, transmittance, LightStrategy, SegmentEnd, SubpathState};

impl Ctx<'_, '_> {
    /// s = 0: emission found by the camera walk, weighted against NEE and the light
    /// subpaths that could have produced the same path.
    pub(super) fn emission(&self, si: &SurfaceInteraction, light_index: u32, st: &SubpathState) -> Color {
        let scene = self.scene();
        let light = &scene.lights[light_index as usize];
        let le = light.radiance_area(si.ng, si, -st.dir);
        if le.is_black() {
            return Color::BLACK;
        }
        if st.path_length == 1 {
            // Seen directly by the camera: the only technique for it (weight 1), or hidden.
            return if self.r.settings.hide_emitters { Color::BLACK } else { le };
        }
        let mode = self.r.settings.mode;
        if mode.uses_vm() && !mode.uses_vc() {
            // Merging-only modes: paths with a non-delta vertex are the merges'.
            return if st.specular_path { le } else { Color::BLACK };
        }
        // p_direct with next-event selection, p_emit with emission selection.
        let pdf_pos = scene.shapes[si.shape as usize].pdf_position();
        let direct_pdf_a = pdf_pos * scene.light_sampler.pmf(light_index as usize);
        let emission_pdf_w = pdf_pos * geo_cos(si, st.dir) * INV_PI * scene.emission_sampler.pmf(light_index as usize);
        le * mis::weight_hit_light(st, direct_pdf_a, emission_pdf_w, &self.c)
    }

    /// s = 0 for the lights at infinity: the camera walk left the scene along `st.dir` (the
    /// quantities are those after the last scattering: no distance, no cosine at the light;
    /// SmallVCM's background light, report eq. 43 with p_direct the direction's solid-angle
    /// density). Directional lights cannot be hit.
    pub(super) fn escaped(&self, st: &SubpathState) -> Color {
        let scene = self.scene();
        let mode = self.r.settings.mode;
        let mut sum = Color::BLACK;
        for &li in &scene.infinite_lights {
            let light = &scene.lights[li as usize];
            if light.is_delta() {
                continue;
            }
            let le = light.radiance_infinite(st.dir);
            if le.is_black() {
                continue;
            }
            if st.path_length == 1 {
                // The background seen directly by the camera: hidden as Mitsuba 3 hides it.
                if !self.r.settings.hide_emitters {
                    sum += le;
                }
            } else if mode.uses_vm() && !mode.uses_vc() {
                // Merging-only modes: paths with a non-delta vertex are the merges'.
                if st.specular_path {
                    sum += le;
                }
            } else {
                let (direct_pdf_a, emission_pdf_w) = escaped_pdfs(scene, li as usize, st.dir);
                sum += le * mis::weight_hit_light(st, direct_pdf_a, emission_pdf_w, &self.c);
            }
        }
        sum
    }

    /// s = 1: next-event estimation from a camera vertex (report eqs. 39–40).
    /// `own`: the camera vertex's MIS constants when it has a merge radius of its own.
    pub(super) fn nee(
        &self,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        st: &SubpathState,
        sampler: &mut Sampler,
        own: Option<&MisConsts>,
    ) -> Color {
        let c = own.unwrap_or(&self.c);
        // Area lights uniformly by area: the density light subpaths start with (eq. 31).
        next_event(self.scene(), si, LightStrategy::Area, sampler, |ls| {
            let (f, fwd, rev) = bsdf.eval_pdfs(TransportMode::Radiance, si, ls.wi);
            if f.is_black() {
                return Color::BLACK;
            }
            let cos_cam = geo_cos(si, ls.wi);
            let w = mis::weight_nee(
                st,
                fwd,
                rev,
                ls.pdf_dir * ls.pmf,
                ls.pdf_emit * ls.emission_pmf,
                cos_cam,
                ls.cos_light,
                ls.is_delta,
                c,
            );
            f * ls.radiance * (w / (ls.pmf * ls.pdf_dir))
        })
    }

    /// s ≥ 2, t ≥ 2: connects the camera vertex to a light vertex (report eq. 40); the
    /// caller multiplies by both throughputs. `own`: the camera vertex's MIS constants when
    /// it has a merge radius of its own (the light vertex's is the iteration's).
    pub(super) fn connect(
        &self,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        st: &SubpathState,
        lv: &LightVertex,
        own: Option<&MisConsts>,
    ) -> Color {
        let scene = self.scene();
        let to = lv.si.p - si.p;
        let dist2 = to.length_squared();
        if !(dist2 > 0.0) {
            return Color::BLACK;
        }
        let dist = dist2.sqrt();
        let dir = to / dist;
        let (f_cam, cam_fwd, cam_rev) = bsdf.eval_pdfs(TransportMode::Radiance, si, dir);
        if f_cam.is_black() {
            return Color::BLACK;
        }
        let lbsdf = &scene.bsdfs[scene.shapes[lv.si.shape as usize].bsdf as usize];
        let (f_light, light_fwd, light_rev) = lbsdf.eval_pdfs(TransportMode::Importance, &lv.si, -dir);
        if f_light.is_black() {
            return Color::BLACK;
        }
        let cos_cam = geo_cos(si, dir);
        let cos_light = geo_cos(&lv.si, dir);
        let cam_pdf_a = mis::pdf_w_to_a(cam_fwd, dist2, cos_light);
        let light_pdf_a = mis::pdf_w_to_a(light_fwd, dist2, cos_cam);
        let w = match own {
            None => mis::weight_connect(st, &lv.mis, cam_pdf_a, cam_rev, light_pdf_a, light_rev, &self.c),
            Some(oc) => mis::weight_connect_at(st, &lv.mis, cam_pdf_a, cam_rev, light_pdf_a, light_rev, oc, &self.c),
        };
        let c = f_cam * f_light * (w / dist2);
        if c.is_black() {
            return Color::BLACK;
        }
        let tr = transmittance(scene, SegmentEnd::surface(si), SegmentEnd::surface(&lv.si));
        if tr.is_black() {
            return Color::BLACK;
        }
        c * tr
    }

    /// Vertex merging (report eqs. 42–43) with the light vertices within the radius,
    /// normalised by 1/(π r² N_L); the caller multiplies by the camera throughput. `own`: the
    /// camera vertex's radius and MIS constants when it has a radius of its own (footprint
    /// radii: the light vertices take it, [`mis::weight_merge_at`]).
    pub(super) fn merge(
        &self,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        st: &SubpathState,
        own: Option<(f32, MisConsts)>,
    ) -> Color {
        let radius = own.map_or(self.radius, |o| o.0);
        let mode = self.r.settings.mode;
        let max = self.r.max_length;
        let mut sum = Color::BLACK;
        let records = &self.r.merge_slotted;
        // Each non-empty bucket's first records are asked for while its positions are tested.
        let prefetch = |slot: usize| prefetch_record(records, slot);
        self.r.grid.for_each_slot_within_hinted(si.p, radius, prefetch, |slot, _| {
            let lv = &records[slot as usize];
            if lv.path_length + st.path_length > max {
                return;
            }
            let w_light = lv.wi;
            // PPM weighs every merge 1: the BSDF value alone, no densities.
            let (f, w) = if mode == BidirMode::Ppm {
                (bsdf.eval(TransportMode::Radiance, si, w_light), 1.0)
            } else {
                let (f, fwd, rev) = bsdf.eval_pdfs(TransportMode::Radiance, si, w_light);
                let lm = VertexMis { d_vcm: lv.d_vcm, d_vc: 0.0, d_vm: lv.d_vm };
                let w = match &own {
                    None => mis::weight_merge(st, &lm, fwd, rev, &self.c),
                    Some((_, oc)) => mis::weight_merge_at(st, &lm, fwd, rev, oc, &self.c),
                };
                (f, w)
            };
            if f.is_black() {
                return;
            }
            let cos_sh = si.to_local(w_light).z.abs();
            if !(cos_sh > 0.0) {
                return;
            }
            sum += f * lv.throughput * (w / cos_sh);
        });
        let eta = std::f32::consts::PI * radius * radius * self.c.light_paths;
        sum / eta
    }
}

/// Asks the cache for the merge record at `slot` (both lines a 48-byte record can span); a hint
/// that never faults, also for a slot past the end (`wrapping_add` keeps the arithmetic defined).
#[inline(always)]
fn prefetch_record(records: &[MergeRecord], slot: usize) {
    let p = records.as_ptr().wrapping_add(slot) as *const u8;
    prefetch(p);
    prefetch(p.wrapping_add(std::mem::size_of::<MergeRecord>() - 1));
}
