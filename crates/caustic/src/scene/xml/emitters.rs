//! `<emitter>` elements of the XML builder outside shapes (point, spot, directional, constant, envmap).

use super::build::Builder;
use super::tree::Params;
use crate::light::{ConstantLight, DirectionalLight, Envmap, Light, PointLight, SpotLight};
use crate::math::Color;
use crate::scene::SceneError;
use glam::Vec3;

impl<'t> Builder<'t> {
    pub(super) fn top_level_emitter(&mut self, o: usize) -> Result<(), SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let light = match obj.ty.as_str() {
            "area" => return Err(obj.loc.error("an <emitter type=\"area\"> must be nested inside a <shape>")),
            "point" => {
                let intensity = p.color("intensity", Color::WHITE)?;
                let position = match (p.vec3_opt("position")?, p.transform_opt("to_world")?) {
                    (Some(_), Some(_)) => return Err(obj.loc.error("give either position or to_world, not both")),
                    (Some(pos), None) => pos,
                    (None, Some(t)) => t.point(Vec3::ZERO),
                    (None, None) => Vec3::ZERO,
                };
                Light::Point(PointLight { position, intensity })
            }
            "spot" => {
                let intensity = p.color("intensity", Color::WHITE)?;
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
                if let Some(q) = p.get("texture") {
                    return Err(q.loc.error("spot light textures are not supported yet"));
                }
                Light::Spot(SpotLight::new(&to_world, intensity, cutoff, beam))
            }
            "directional" => {
                let irradiance = p.color("irradiance", Color::WHITE)?;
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
                let radiance = p.color("radiance", Color::WHITE)?;
                Light::Constant(ConstantLight { radiance, scene_center: Vec3::ZERO, scene_radius: 1.0 })
            }
            "envmap" => {
                let (file, floc) = p.string_required("filename")?;
                let scale = p.float("scale", 1.0)?;
                if !(scale >= 0.0) {
                    return Err(obj.loc.error(format!("envmap scale is {scale}; expected a non-negative value")));
                }
                let to_world = p.transform("to_world")?;
                match p.string("filter_type", "bilinear")? {
                    "bilinear" => {}
                    "nearest" => {
                        self.warn(&obj.loc, "filter_type 'nearest' is not supported; using bilinear filtering")
                    }
                    other => {
                        return Err(obj
                            .loc
                            .error(format!("unknown filter_type '{other}' (expected bilinear or nearest)")))
                    }
                }
                if p.bool("mis_compensation", false)? {
                    self.warn(&obj.loc, "mis_compensation is not supported; ignored");
                }
                let path = floc.resolve(file, &self.search_dirs());
                self.note_file(&path);
                let bitmap = self.load_bitmap(&path, false, floc)?;
                Light::Envmap(Envmap::new(bitmap, scale, to_world))
            }
            other => {
                return Err(obj.loc.error(format!(
                    "unknown emitter type '{other}' (supported: area, point, spot, directional, constant, envmap)"
                )))
            }
        };
        self.sampling_weight(&p)?;
        p.finish()?;
        self.lights.push(light);
        Ok(())
    }

    // -----------------------------------------------------------------------------------------
    // Sensor, film, sampler, filter, integrator
    // -----------------------------------------------------------------------------------------
}
