//! `aov` — Mitsuba 3's arbitrary output variables integrator (src/integrators/aov.cpp): what
//! the camera ray hits first, as extra film channels, beside the images of nested integrators.
//!
//! | parameter        | type       | default | meaning |
//! |------------------|------------|---------|---------|
//! | aovs             | string     | (required) | comma-separated `name:type` pairs, e.g. `dd.y:depth,nn:sh_normal` |
//! | (nested plugins) | integrator | —       | per-pixel integrators whose images are stored as `name.R`, `name.G`, `name.B`, `name.A` (and their own channels); the first one's image is the render's RGB |
//!
//! AOV types and their channels (Mitsuba's): `depth` (`name.T`, the ray distance from the
//! camera ray's origin on the near plane, 0 on a miss), `position` (`.X .Y .Z`), `uv`
//! (`.U .V`), `geo_normal` (`.X .Y .Z`, the face normal by winding), `sh_normal` (`.X .Y .Z`,
//! the shading normal, a normal map's included), `dp_du` (`.X .Y .Z`), `prim_index` (`.I`),
//! `shape_index` (`.I`, 1 + the shape's index in the scene, 0 on a miss). A miss gives 0 in
//! every channel. `albedo`, `dp_dv`, `duv_dx` and `duv_dy` are not supported (an error naming
//! them). Like Mitsuba, each nested integrator draws the same sample stream as it would alone,
//! and its alpha (`.A`) is 1 where the camera ray hits a surface or, unless it hides
//! emitters, where the scene has an environment; integer AOVs are averaged by the pixel
//! filter (fractional at edges).

use super::moment::{nested_integrators, NestedParser};
use super::{Integrator, IntegratorSettings};
use crate::bsdf::Bsdf;
use crate::geometry::Ray;
use crate::math::{Color, Sampler};
use crate::scene::params::ParamSet;
use crate::scene::{Scene, SceneError};

/// One AOV type of the `aovs` string.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AovKind {
    Depth,
    Position,
    Uv,
    GeoNormal,
    ShNormal,
    DpDu,
    PrimIndex,
    ShapeIndex,
}

impl AovKind {
    fn parse(ty: &str) -> Option<AovKind> {
        Some(match ty {
            "depth" => AovKind::Depth,
            "position" => AovKind::Position,
            "uv" => AovKind::Uv,
            "geo_normal" => AovKind::GeoNormal,
            "sh_normal" => AovKind::ShNormal,
            "dp_du" => AovKind::DpDu,
            "prim_index" => AovKind::PrimIndex,
            "shape_index" => AovKind::ShapeIndex,
            _ => return None,
        })
    }

    /// Mitsuba's channel suffixes.
    fn suffixes(self) -> &'static [&'static str] {
        match self {
            AovKind::Depth => &["T"],
            AovKind::Position | AovKind::GeoNormal | AovKind::ShNormal | AovKind::DpDu => &["X", "Y", "Z"],
            AovKind::Uv => &["U", "V"],
            AovKind::PrimIndex | AovKind::ShapeIndex => &["I"],
        }
    }
}

const SUPPORTED: &str = "depth, position, uv, geo_normal, sh_normal, dp_du, prim_index, shape_index";

#[derive(Clone, Debug, PartialEq)]
pub struct AovSettings {
    pub aovs: Vec<(String, AovKind)>,
    pub nested: Vec<(String, IntegratorSettings)>,
}

impl AovSettings {
    /// `aov`'s parameters (the table above); nested integrators built with `parse`.
    pub fn from_params(p: &ParamSet, parse: NestedParser) -> Result<AovSettings, SceneError> {
        let nested = nested_integrators(p, parse)?;
        let spec = p.string("aovs", "")?;
        let mut aovs = Vec::new();
        for token in spec.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            let bad = |m: String| p.error_at("aovs", m);
            let (name, ty) = token
                .split_once(':')
                .filter(|(n, t)| !n.is_empty() && !t.is_empty() && !t.contains(':'))
                .ok_or_else(|| bad(format!("AOV '{token}' of {}: expected a name:type pair", p.what())))?;
            let kind = AovKind::parse(ty).ok_or_else(|| {
                bad(format!("AOV type '{ty}' (in '{token}') of {} is not supported (supported: {SUPPORTED})", p.what()))
            })?;
            aovs.push((name.to_string(), kind));
        }
        if aovs.is_empty() && nested.is_empty() {
            return Err(p.error(format!(
                "{} has no AOVs: give <string name=\"aovs\" value=\"name:type,…\"/> ({SUPPORTED}) or a nested integrator",
                p.what()
            )));
        }
        Ok(AovSettings { aovs, nested })
    }
}

/// The AOV integrator with its nested integrators built.
#[derive(Debug)]
pub struct AovIntegrator {
    pub aovs: Vec<(String, AovKind)>,
    pub nested: Vec<(String, Integrator)>,
    counts: Vec<usize>,
}

impl AovIntegrator {
    pub fn new(aovs: Vec<(String, AovKind)>, nested: Vec<(String, Integrator)>) -> AovIntegrator {
        let counts = nested.iter().map(|(_, i)| i.channel_names().len()).collect();
        AovIntegrator { aovs, nested, counts }
    }

    /// Mitsuba's channel names: each nested integrator's R, G, B, A and own channels, then the
    /// AOVs.
    pub fn channel_names(&self) -> Vec<String> {
        let mut names = Vec::new();
        for (name, integrator) in &self.nested {
            names.extend(["R", "G", "B", "A"].map(|c| format!("{name}.{c}")));
            names.extend(integrator.channel_names().into_iter().map(|c| format!("{name}.{c}")));
        }
        for (name, kind) in &self.aovs {
            names.extend(kind.suffixes().iter().map(|s| format!("{name}.{s}")));
        }
        names
    }

    /// Writes the channels (as many as [`Self::channel_names`]) for the camera ray `ray`;
    /// returns the first nested integrator's radiance (black without one).
    pub fn sample(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler, channels: &mut [f32]) -> Color {
        let hit = scene.intersect_with_uv(ray);
        let start = sampler.clone();
        let mut result = Color::BLACK;
        let mut at = 0;
        for (i, ((_, integrator), &k)) in self.nested.iter().zip(&self.counts).enumerate() {
            // Each nested integrator sees the stream it would see rendering alone (Mitsuba
            // renders each with the same seed).
            let mut s = start.clone();
            let l = integrator.sample(scene, ray, &mut s, &mut channels[at + 4..at + 4 + k]);
            let l = if l.is_valid() { l } else { Color::BLACK };
            let alpha = hit.is_some() || (!scene.infinite_lights.is_empty() && !integrator.hides_emitters());
            channels[at..at + 4].copy_from_slice(&[l.r, l.g, l.b, if alpha { 1.0 } else { 0.0 }]);
            at += 4 + k;
            if i == 0 {
                result = l;
                *sampler = s;
            }
        }
        for &(_, kind) in &self.aovs {
            let n = kind.suffixes().len();
            let out = &mut channels[at..at + n];
            at += n;
            let Some(si) = &hit else {
                out.fill(0.0);
                continue;
            };
            let v3 = |out: &mut [f32], v: glam::Vec3| out.copy_from_slice(&v.to_array());
            match kind {
                AovKind::Depth => out[0] = si.t,
                AovKind::Position => v3(out, si.p),
                AovKind::Uv => out.copy_from_slice(&si.uv.to_array()),
                AovKind::GeoNormal => v3(out, si.winding_normal()),
                AovKind::ShNormal => {
                    let bsdf = &scene.bsdfs[scene.shapes[si.shape as usize].bsdf as usize];
                    let n = match bsdf {
                        Bsdf::NormalMap(nm) => si.to_world(nm.perturb(si).1.n),
                        Bsdf::BumpMap(bm) => si.to_world(bm.perturb(si).1.n),
                        _ => si.sh_frame.n,
                    };
                    v3(out, n)
                }
                AovKind::DpDu => v3(out, si.dp_du),
                AovKind::PrimIndex => out[0] = si.prim as f32,
                AovKind::ShapeIndex => out[0] = (si.shape + 1) as f32,
            }
        }
        for v in channels.iter_mut() {
            if !v.is_finite() {
                *v = 0.0;
            }
        }
        result
    }
}
