//! `<medium>` and `<phase>` elements of the XML builder, and the media shapes and sensors
//! refer to (Mitsuba 3: a shape's nested or referenced media named `interior` and
//! `exterior`, a sensor's medium of any name). Each medium object is built once, however many
//! shapes refer to it (`Scene::media` index).

use super::build::Builder;
use super::tree::{Kind, Params, Value};
use super::volumes::Range;
use crate::math::Color;
use crate::medium::volume::VolumeData;
use crate::medium::{Homogeneous, Medium, MediumKind, PhaseFunction};
use crate::scene::SceneError;

impl<'t> Builder<'t> {
    /// The index in `Scene::media` of the medium object `o`, building it on first use.
    pub(super) fn medium(&mut self, o: usize) -> Result<u32, SceneError> {
        if let Some(&i) = self.medium_index.get(&o) {
            return Ok(i);
        }
        self.enter(o)?;
        let r = self.build_medium(o);
        self.leave();
        let m = r?;
        let i = self.media.len() as u32;
        self.media.push(m);
        self.medium_index.insert(o, i);
        Ok(i)
    }

    fn build_medium(&mut self, o: usize) -> Result<Medium, SceneError> {
        let tree = self.tree;
        let obj = &tree.objects[o];
        let p = Params::new(tree, o);
        let name = obj.id.clone().unwrap_or_else(|| format!("{} (line {})", obj.ty, obj.loc.line));
        let kind = match obj.ty.as_str() {
            "homogeneous" => {
                // Mitsuba 3's homogeneous.cpp reads both with `get_volume`, as the heterogeneous
                // medium does: an <rgb> is a bounded reflectance there (values in [0, 1],
                // larger extinctions through `scale` or a constvolume).
                let sigma_t = self.homogeneous_param(&p, "sigma_t", 1.0, Range::NonNegative)?;
                let albedo = self.homogeneous_param(&p, "albedo", 0.75, Range::Unit)?;
                let scale = p.float("scale", 1.0)?;
                if !(scale >= 0.0) || !scale.is_finite() {
                    let l = p.get("scale").map(|q| &q.loc).unwrap_or(&obj.loc);
                    return Err(l.error(format!("scale is {scale}; expected a finite value ≥ 0")));
                }
                // Mitsuba 3's optimisation switch; the closed forms need it not.
                let _ = p.bool("has_spectral_extinction", true)?;
                let sigma_t = sigma_t * scale;
                if !sigma_t.is_valid() {
                    return Err(obj.loc.error("sigma_t · scale is not finite"));
                }
                MediumKind::Homogeneous(Homogeneous::new(sigma_t, albedo))
            }
            "heterogeneous" => MediumKind::Heterogeneous(self.heterogeneous_medium(&p)?),
            other => {
                return Err(obj
                    .loc
                    .error(format!("unknown medium type '{other}' (supported: homogeneous, heterogeneous)")));
            }
        };
        let sample_emitters = p.bool("sample_emitters", true)?;
        let phase = match p.nested_one(Kind::Phase)? {
            Some((ph, _)) => self.phase(ph)?,
            None => PhaseFunction::Isotropic,
        };
        p.finish()?;
        Ok(Medium { name, phase, kind, sample_emitters })
    }

    /// A constant parameter of a homogeneous medium ([`Builder::volume_param`]: the checks of
    /// the heterogeneous medium's volumes); a grid volume is an error naming the element.
    fn homogeneous_param(
        &mut self,
        p: &Params,
        name: &'static str,
        default: f32,
        range: Range,
    ) -> Result<Color, SceneError> {
        let vol = self.volume_param(p, name, default, range)?;
        match &vol.data {
            VolumeData::Const(c) => Ok(c.value),
            VolumeData::Grid(_) => {
                let l = p.get(name).map(|q| &q.loc).unwrap_or(p.loc());
                Err(l.error(format!(
                    "parameter '{name}' of {} is a grid volume; a homogeneous medium takes a constant (use <medium type=\"heterogeneous\">)",
                    p.what()
                )))
            }
        }
    }

    /// `<phase type="isotropic">` or `<phase type="hg">` (`g` in (−1, 1), default 0.8).
    fn phase(&mut self, o: usize) -> Result<PhaseFunction, SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let f = match obj.ty.as_str() {
            "isotropic" => PhaseFunction::Isotropic,
            "hg" => {
                let g = p.float("g", PhaseFunction::DEFAULT_HG_G)?;
                if !(g > -1.0 && g < 1.0) {
                    let l = p.get("g").map(|q| &q.loc).unwrap_or(&obj.loc);
                    return Err(l.error(format!("g is {g}; the asymmetry parameter must lie in (-1, 1)")));
                }
                PhaseFunction::HenyeyGreenstein { g }
            }
            other => return Err(obj.loc.error(format!("unknown phase function '{other}' (supported: isotropic, hg)"))),
        };
        p.finish()?;
        Ok(f)
    }

    /// A shape's `interior` and `exterior` media (nested or referenced; any other name is an
    /// error).
    pub(super) fn shape_media(&mut self, p: &Params) -> Result<(Option<u32>, Option<u32>), SceneError> {
        let (mut interior, mut exterior) = (None, None);
        for (m, prop) in p.nested(Kind::Medium) {
            let slot = match prop.name.as_deref() {
                Some("interior") => &mut interior,
                Some("exterior") => &mut exterior,
                other => {
                    return Err(prop.loc.error(format!(
                        "a medium in {} must be named \"interior\" or \"exterior\" (got {})",
                        p.what(),
                        other.map_or("no name".to_string(), |n| format!("\"{n}\""))
                    )))
                }
            };
            if slot.is_some() {
                return Err(prop.loc.error(format!("{} has two media named the same", p.what())));
            }
            *slot = Some(self.medium(m)?);
        }
        // A reference under those names to something that is not a medium.
        for name in ["interior", "exterior"] {
            if let Some(q) = p.get(name) {
                if let Value::Object(o) = q.value {
                    if self.tree.objects[o].kind != Kind::Medium {
                        return Err(q.loc.error(format!(
                            "'{name}' refers to a <{}>; expected a <medium>",
                            self.tree.objects[o].kind.tag()
                        )));
                    }
                }
            }
        }
        Ok((interior, exterior))
    }

    /// The sensor's medium (at most one, any name).
    pub(super) fn sensor_medium(&mut self, p: &Params) -> Result<Option<u32>, SceneError> {
        match p.nested_one(Kind::Medium)? {
            Some((m, _)) => Ok(Some(self.medium(m)?)),
            None => Ok(None),
        }
    }
}
