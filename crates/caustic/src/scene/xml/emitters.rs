//! `<emitter>` elements of the XML builder outside shapes (point, spot, projector, directional,
//! constant, envmap). Emitted quantities given as spectra are reduced to RGB as Mitsuba's
//! `get_emissive_texture` does ([`SpectrumRole::Emission`]).

use super::build::Builder;
use super::tree::Params;
use crate::light::{projector, ConstantLight, DirectionalLight, Envmap, Light, PointLight, Projector, SpotLight};
use crate::math::{Color, SpectrumRole};
use crate::scene::SceneError;
use glam::Vec3;

impl<'t> Builder<'t> {
    pub(super) fn top_level_emitter(&mut self, o: usize) -> Result<(), SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let light = match obj.ty.as_str() {
            "area" => return Err(obj.loc.error("an <emitter type=\"area\"> must be nested inside a <shape>")),
            "point" => {
                let intensity = p.emission("intensity", Color::WHITE)?;
                let position = match (p.vec3_opt("position")?, p.transform_opt("to_world")?) {
                    (Some(_), Some(_)) => return Err(obj.loc.error("give either position or to_world, not both")),
                    (Some(pos), None) => pos,
                    (None, Some(t)) => t.point(Vec3::ZERO),
                    (None, None) => Vec3::ZERO,
                };
                Light::Point(PointLight { position, intensity })
            }
            "spot" => {
                let intensity = p.emission("intensity", Color::WHITE)?;
                let to_world = p.transform("to_world")?;
                let cutoff = p.float("cutoff_angle", 20.0)?;
                if !(cutoff > 0.0 && cutoff <= 90.0) {
                    return Err(obj
                        .loc
                        .error(format!("cutoff_angle is {cutoff}; expected a value in (0, 90] degrees")));
                }
                let beam = p.float("beam_width", cutoff * 0.75)?;
                if !(beam >= 0.0) {
                    return Err(obj.loc.error(format!("beam_width is {beam}; expected a non-negative angle")));
                }
                if beam > cutoff {
                    self.warn(&obj.loc, format!("beam_width {beam} exceeds cutoff_angle {cutoff}; clamped"));
                }
                let spot = SpotLight::new(&to_world, intensity, cutoff, beam);
                if p.has("texture") {
                    let texture = self.texture_param(&p, "texture", 1.0)?;
                    if texture.is_constant() {
                        let q = p.get("texture").map(|q| &q.loc).unwrap_or(&obj.loc);
                        return Err(q.error(
                            "the spot light's texture must vary over the cone (e.g. a bitmap); give a constant as intensity",
                        ));
                    }
                    Light::Spot(spot.with_texture(texture))
                } else {
                    Light::Spot(spot)
                }
            }
            "directional" => {
                let irradiance = p.emission("irradiance", Color::WHITE)?;
                let d = match (p.vec3_opt("direction")?, p.transform_opt("to_world")?) {
                    (Some(_), Some(_)) => return Err(obj.loc.error("give either direction or to_world, not both")),
                    (Some(d), None) => d,
                    (None, Some(t)) => t.vector(Vec3::Z),
                    (None, None) => Vec3::Z,
                };
                if !(d.length() > 0.0) {
                    return Err(obj.loc.error("the direction of a directional light must not be zero"));
                }
                Light::Directional(DirectionalLight {
                    direction: d.normalize(),
                    irradiance,
                    scene_center: Vec3::ZERO,
                    scene_radius: 1.0,
                })
            }
            "constant" => {
                let radiance = p.emission("radiance", Color::WHITE)?;
                Light::Constant(ConstantLight { radiance, scene_center: Vec3::ZERO, scene_radius: 1.0 })
            }
            "envmap" => {
                let (file, floc) = p.string_required("filename")?;
                let scale = p.float("scale", 1.0)?;
                if !(scale >= 0.0) {
                    return Err(obj.loc.error(format!("envmap scale is {scale}; expected a non-negative value")));
                }
                let to_world = p.transform("to_world")?;
                // Mitsuba 3's envmap has no filter_type (always bilinear): an unknown parameter.
                // mis_compensation (Karlík et al. 2019) only reshapes Mitsuba's sampling
                // density, not the image; caustic keeps its uncompensated density, which its
                // light-only estimators (photon emission, light tracing) need: noted, not an error.
                if p.bool("mis_compensation", false)? {
                    self.warn(&obj.loc, "mis_compensation only changes the noise in Mitsuba; caustic samples the map without it");
                }
                let path = floc.resolve(file, &self.search_dirs());
                self.note_file(&path);
                let bitmap = self.load_bitmap(&path, false, floc)?;
                Light::Envmap(Envmap::new(bitmap, scale, to_world))
            }
            "projector" => {
                let irradiance = self.texture_param_as(&p, "irradiance", 1.0, SpectrumRole::Emission)?;
                let scale = p.float("scale", 1.0)?;
                if !(scale >= 0.0) {
                    return Err(obj.loc.error(format!("projector scale is {scale}; expected a non-negative value")));
                }
                let (w, h) = projector::resolution(&irradiance);
                let x_fov = x_fov(&p, w as f64 / h as f64)?;
                let to_world = p.transform("to_world")?;
                Light::Projector(Projector::new(&to_world, irradiance, scale, x_fov))
            }
            other => {
                return Err(obj.loc.error(format!(
                    "unknown emitter type '{other}' (supported: area, point, spot, projector, directional, constant, envmap)"
                )))
            }
        };
        self.sampling_weight(&p)?;
        p.finish()?;
        self.lights.push(light);
        Ok(())
    }
}

/// The horizontal field of view (degrees) of a projector: Mitsuba's `parse_fov` (`fov` on
/// `fov_axis`, or a 35 mm `focal_length`, default 50mm, as a diagonal), for an image of
/// width / height `aspect`.
fn x_fov(p: &Params, aspect: f64) -> Result<f32, SceneError> {
    let loc_of = |name: &'static str| p.get(name).map(|q| &q.loc).unwrap_or(p.loc());
    let (fov, axis) = match (p.has("fov"), p.has("focal_length")) {
        (true, true) => return Err(p.loc().error("give either fov or focal_length, not both")),
        (true, false) => {
            let fov = p.float("fov", 45.0)? as f64;
            let axis = p.string("fov_axis", "x")?.to_ascii_lowercase();
            let axis = match axis.as_str() {
                "smaller" if aspect > 1.0 => "y".to_string(),
                "smaller" => "x".to_string(),
                "larger" if aspect > 1.0 => "x".to_string(),
                "larger" => "y".to_string(),
                a @ ("x" | "y" | "diagonal") => a.to_string(),
                other => {
                    return Err(loc_of("fov_axis")
                        .error(format!("unknown fov_axis '{other}' (expected x, y, diagonal, smaller or larger)")))
                }
            };
            (fov, axis)
        }
        (false, _) => {
            let s = p.string("focal_length", "50mm")?;
            let v: f64 = s.trim().trim_end_matches("mm").trim().parse().map_err(|_| {
                loc_of("focal_length").error(format!("cannot parse focal_length '{s}' (expected e.g. \"50mm\")"))
            })?;
            if !(v > 0.0 && v.is_finite()) {
                return Err(loc_of("focal_length").error(format!("focal_length is {v}; expected a positive value")));
            }
            ((2.0 * ((36.0f64 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * v)).atan()).to_degrees(), "diagonal".to_string())
        }
    };
    if !(fov > 0.0 && fov < 180.0) {
        return Err(loc_of("fov").error(format!("fov is {fov}; expected a value in (0, 180) degrees")));
    }
    let half = 0.5 * fov.to_radians();
    let x = match axis.as_str() {
        "x" => fov,
        "y" => (2.0 * (half.tan() * aspect).atan()).to_degrees(),
        _ => {
            let diagonal = 2.0 * half.tan();
            let width = diagonal / (1.0 + 1.0 / (aspect * aspect)).sqrt();
            (2.0 * (0.5 * width).atan()).to_degrees()
        }
    };
    Ok(x as f32)
}
