//! BSDF plugins with Mitsuba 3's parameter names and defaults.
//!
//! | type            | parameters (defaults) |
//! |-----------------|-----------------------|
//! | diffuse         | reflectance (0.5) |
//! | dielectric, thindielectric | int_ior (bk7 = 1.5046), ext_ior (air = 1.000277), specular_reflectance (1), specular_transmittance (1) |
//! | conductor       | material (none) or eta (0) + k (1), specular_reflectance (1) |
//! | roughconductor  | as conductor + distribution (beckmann), alpha (0.1) or alpha_u + alpha_v, sample_visible (true) |
//! | roughdielectric | as dielectric + distribution, alpha / alpha_u + alpha_v, sample_visible |
//! | plastic         | diffuse_reflectance (0.5), specular_reflectance (1), int_ior (polypropylene = 1.49), ext_ior (air), nonlinear (false) |
//! | roughplastic    | as plastic + distribution (beckmann), alpha (0.1), sample_visible |
//! | phong           | diffuse_reflectance (0.5), specular_reflectance (0.2), exponent (30, finite > 0); Mitsuba 0.6's plugin, also as diffuseReflectance, specularReflectance |
//! | twosided        | one nested BSDF (both sides) or two (front, back) |
//! | mask            | opacity (0.5), one nested BSDF |
//! | normalmap       | normalmap (bitmap texture, raw), one nested BSDF |
//! | principled      | base_color (0.5), roughness (0.5), anisotropic, metallic, spec_trans, spec_tint, sheen, sheen_tint, flatness, clearcoat (all 0, off unless given), clearcoat_gloss (0), eta or specular (0.5), diffuse_reflectance_ / main_specular_ / clearcoat_sampling_rate (1) |
//! | principledthin  | base_color, roughness, anisotropic, spec_trans, spec_tint, sheen, sheen_tint, flatness, diff_trans (0..2), eta (1.5, texture), four sampling rates (1) |
//! | blendbsdf       | weight (float/texture, required), two nested BSDFs |
//! | null            | — (an invisible surface) |

use super::build::Builder;
use super::tree::{Kind, Params, Value};
use super::values::{ior_by_name, IOR_TABLE};
use crate::bsdf::principled_helpers::LobeWeight;
use crate::bsdf::{
    named_conductor, BlendBsdf, Bsdf, BumpMap, Conductor, Dielectric, Diffuse, Mask, MicrofacetType, NormalMap, Null,
    Phong, Plastic, Principled, PrincipledIor, PrincipledThin, RoughConductor, RoughDielectric, RoughPlastic,
    ThinDielectric, TwoSided,
};
use crate::math::Color;
use crate::scene::SceneError;
use crate::texture::Texture;

const BSDF_TYPES: &str = "diffuse, dielectric, thindielectric, conductor, roughconductor, roughdielectric, plastic, \
     roughplastic, phong, twosided, mask, normalmap, bumpmap, principled, principledthin, blendbsdf, null";

impl Builder<'_> {
    /// Index into the scene's BSDF list of the BSDF object `o` (built once, shared).
    pub(super) fn bsdf_index(&mut self, o: usize) -> Result<u32, SceneError> {
        if let Some(&i) = self.bsdf_index.get(&o) {
            return Ok(i);
        }
        let b = self.bsdf_value(o)?;
        let i = self.bsdfs.len() as u32;
        self.bsdfs.push(b);
        self.bsdf_index.insert(o, i);
        Ok(i)
    }

    /// The BSDF object `o` as a value (nested BSDFs are held by value).
    pub(super) fn bsdf_value(&mut self, o: usize) -> Result<Bsdf, SceneError> {
        if let Some(b) = self.bsdf_values.get(&o) {
            return Ok(b.clone());
        }
        self.enter(o)?;
        let b = self.build_bsdf(o)?;
        self.leave();
        self.bsdf_values.insert(o, b.clone());
        Ok(b)
    }

    fn build_bsdf(&mut self, o: usize) -> Result<Bsdf, SceneError> {
        let tree = self.tree;
        let obj = &tree.objects[o];
        let p = Params::new(tree, o);
        let b = match obj.ty.as_str() {
            "diffuse" => Bsdf::Diffuse(Diffuse::new(self.texture_param(&p, "reflectance", 0.5)?)),
            "dielectric" | "thindielectric" => {
                let int_ior = ior(&p, "int_ior", 1.5046)?;
                let ext_ior = ior(&p, "ext_ior", 1.000277)?;
                let r = self.texture_param(&p, "specular_reflectance", 1.0)?;
                let t = self.texture_param(&p, "specular_transmittance", 1.0)?;
                if obj.ty == "dielectric" {
                    Bsdf::Dielectric(Dielectric::new(int_ior, ext_ior, r, t))
                } else {
                    Bsdf::ThinDielectric(ThinDielectric::new(int_ior, ext_ior, r, t))
                }
            }
            "conductor" => {
                let (eta, k) = conductor_ior(&p)?;
                let r = self.texture_param(&p, "specular_reflectance", 1.0)?;
                Bsdf::Conductor(Conductor::new(eta, k, r))
            }
            "roughconductor" => {
                let dist = self.distribution(&p)?;
                let (au, av) = self.alphas(&p, true)?;
                let (eta, k) = conductor_ior(&p)?;
                let r = self.texture_param(&p, "specular_reflectance", 1.0)?;
                Bsdf::RoughConductor(RoughConductor::new(dist, au, av, eta, k, r))
            }
            "roughdielectric" => {
                let dist = self.distribution(&p)?;
                let (au, av) = self.alphas(&p, true)?;
                let int_ior = ior(&p, "int_ior", 1.5046)?;
                let ext_ior = ior(&p, "ext_ior", 1.000277)?;
                let r = self.texture_param(&p, "specular_reflectance", 1.0)?;
                let t = self.texture_param(&p, "specular_transmittance", 1.0)?;
                Bsdf::RoughDielectric(RoughDielectric::new(dist, au, av, int_ior, ext_ior, r, t))
            }
            "plastic" | "roughplastic" => {
                let int_ior = ior(&p, "int_ior", 1.49)?;
                let ext_ior = ior(&p, "ext_ior", 1.000277)?;
                let d = self.texture_param(&p, "diffuse_reflectance", 0.5)?;
                let s = self.texture_param(&p, "specular_reflectance", 1.0)?;
                let nonlinear = p.bool("nonlinear", false)?;
                if obj.ty == "plastic" {
                    Bsdf::Plastic(Plastic::new(int_ior, ext_ior, d, s, nonlinear))
                } else {
                    let dist = self.distribution(&p)?;
                    let (alpha, _) = self.alphas(&p, false)?;
                    Bsdf::RoughPlastic(RoughPlastic::new(dist, alpha, int_ior, ext_ior, d, s, nonlinear))
                }
            }
            "phong" => {
                let d = self.texture_param(&p, alias(&p, "diffuse_reflectance", "diffuseReflectance")?, 0.5)?;
                let s = self.texture_param(&p, alias(&p, "specular_reflectance", "specularReflectance")?, 0.2)?;
                let exponent = p.float("exponent", 30.0)?;
                if !(exponent > 0.0) {
                    let loc = p.get("exponent").map(|q| &q.loc).unwrap_or(p.loc());
                    return Err(loc.error(format!(
                        "parameter 'exponent' of {} is {exponent}; expected a finite value > 0",
                        p.what()
                    )));
                }
                Bsdf::Phong(Phong::new(d, s, exponent))
            }
            "twosided" => {
                let nested = p.nested(Kind::Bsdf);
                let (front, back) = match nested.as_slice() {
                    [(f, _)] => {
                        let f = self.bsdf_value(*f)?;
                        (f.clone(), f)
                    }
                    [(f, _), (b, _)] => (self.bsdf_value(*f)?, self.bsdf_value(*b)?),
                    _ => {
                        return Err(obj.loc.error(format!(
                            "<bsdf type=\"twosided\"> needs one or two nested BSDFs, got {}",
                            nested.len()
                        )))
                    }
                };
                Bsdf::TwoSided(TwoSided::new(front, back))
            }
            "mask" => {
                let opacity = self.texture_param(&p, "opacity", 0.5)?;
                let nested = self.one_nested_bsdf(&p)?;
                Bsdf::Mask(Mask::new(opacity, nested))
            }
            "normalmap" => {
                let Some(q) = p.get("normalmap") else {
                    return Err(obj
                        .loc
                        .error("<bsdf type=\"normalmap\"> needs a <texture name=\"normalmap\" type=\"bitmap\">"));
                };
                let Value::Object(t) = q.value else { return Err(p.type_error(q, "a <texture type=\"bitmap\">")) };
                if tree.objects[t].kind != Kind::Texture {
                    return Err(p.type_error(q, "a <texture type=\"bitmap\">"));
                }
                let bitmap = self.bitmap_texture(t)?;
                let raw = Params::new(tree, t).get("raw").is_some_and(|r| matches!(r.value, Value::Boolean(true)));
                if !raw {
                    self.warn(
                        &q.loc,
                        "normal maps should be loaded with <boolean name=\"raw\" value=\"true\"/> (no sRGB decoding)",
                    );
                }
                let nested = self.one_nested_bsdf(&p)?;
                Bsdf::NormalMap(NormalMap::new(bitmap, nested))
            }
            "bumpmap" => {
                // Mitsuba 3: exactly one nested texture (any name) and one nested BSDF.
                let textures = p.nested(Kind::Texture);
                let [(t, _)] = textures.as_slice() else {
                    return Err(obj.loc.error(format!(
                        "<bsdf type=\"bumpmap\"> needs exactly one nested <texture> (the height), got {}",
                        textures.len()
                    )));
                };
                let t = *t;
                let height = self.texture_object(t)?;
                if matches!(height, Texture::MeshAttribute(_)) {
                    return Err(obj.loc.error(
                        "<bsdf type=\"bumpmap\">: a mesh_attribute texture has no gradient (as in Mitsuba 3); use a bitmap",
                    ));
                }
                let scale = p.float("scale", 1.0)?;
                let flip_invalid_normals = p.bool("flip_invalid_normals", true)?;
                let use_shadowing_function = p.bool("use_shadowing_function", true)?;
                let nested = self.one_nested_bsdf(&p)?;
                let mut b = BumpMap::new(height, scale, nested);
                b.flip_invalid_normals = flip_invalid_normals;
                b.use_shadowing_function = use_shadowing_function;
                Bsdf::BumpMap(b)
            }
            "principled" => Bsdf::Principled(self.principled(&p)?),
            "principledthin" => Bsdf::PrincipledThin(self.principled_thin(&p)?),
            "blendbsdf" => {
                if !p.has("weight") {
                    return Err(obj.loc.error("<bsdf type=\"blendbsdf\"> needs a 'weight' (<float> or <texture>)"));
                }
                let weight = self.texture_param(&p, "weight", 0.5)?;
                let nested = p.nested(Kind::Bsdf);
                let [(a, _), (b, _)] = nested.as_slice() else {
                    return Err(obj.loc.error(format!(
                        "<bsdf type=\"blendbsdf\"> needs exactly two nested BSDFs, got {}",
                        nested.len()
                    )));
                };
                let (a, b) = (*a, *b);
                Bsdf::BlendBsdf(BlendBsdf::new(weight, self.bsdf_value(a)?, self.bsdf_value(b)?))
            }
            "null" => Bsdf::Null(Null),
            other => return Err(obj.loc.error(format!("unknown bsdf type '{other}' (supported: {BSDF_TYPES})"))),
        };
        p.finish()?;
        Ok(b)
    }

    /// A lobe weight of the principled BSDFs: off (`None`) unless given, and given as anything
    /// but the float 0 (Mitsuba's `get_flag`).
    fn lobe_weight(&mut self, p: &Params, name: &'static str) -> Result<LobeWeight, SceneError> {
        match p.get(name).map(|q| &q.value) {
            None => Ok(None),
            Some(Value::Float(f)) if *f == 0.0 => Ok(None),
            Some(_) => Ok(Some(self.texture_param(p, name, 0.0)?)),
        }
    }

    /// A sampling rate of the principled BSDFs: a finite float ≥ 0.
    fn sampling_rate(&self, p: &Params, name: &'static str) -> Result<f32, SceneError> {
        let v = p.float(name, 1.0)?;
        if !(v >= 0.0 && v.is_finite()) {
            let loc = p.get(name).map(|q| &q.loc).unwrap_or(p.loc());
            return Err(loc.error(format!("parameter '{name}' of {} is {v}; expected a finite value >= 0", p.what())));
        }
        Ok(v)
    }

    fn principled(&mut self, p: &Params) -> Result<Principled, SceneError> {
        let spec_trans = self.lobe_weight(p, "spec_trans")?;
        let ior = match (p.has("eta"), p.has("specular")) {
            (true, true) => {
                return Err(p.loc().error(format!("{}: give either eta or specular, not both", p.what())));
            }
            (true, false) => PrincipledIor::Eta(positive(p, "eta", 1.5)?),
            (false, _) => PrincipledIor::Specular(p.float("specular", 0.5)?),
        };
        let eta = Principled::relative_ior(ior, spec_trans.is_some());
        if !(eta > 0.0 && eta.is_finite()) {
            return Err(p.loc().error(format!("{}: the relative IOR is {eta}; expected a positive value", p.what())));
        }
        Ok(Principled {
            base_color: self.texture_param(p, "base_color", 0.5)?,
            roughness: self.texture_param(p, "roughness", 0.5)?,
            anisotropic: self.lobe_weight(p, "anisotropic")?,
            metallic: self.lobe_weight(p, "metallic")?,
            spec_trans,
            spec_tint: self.lobe_weight(p, "spec_tint")?,
            sheen: self.lobe_weight(p, "sheen")?,
            sheen_tint: self.lobe_weight(p, "sheen_tint")?,
            flatness: self.lobe_weight(p, "flatness")?,
            clearcoat: self.lobe_weight(p, "clearcoat")?,
            clearcoat_gloss: self.texture_param(p, "clearcoat_gloss", 0.0)?,
            eta,
            diffuse_reflectance_sampling_rate: self.sampling_rate(p, "diffuse_reflectance_sampling_rate")?,
            main_specular_sampling_rate: self.sampling_rate(p, "main_specular_sampling_rate")?,
            clearcoat_sampling_rate: self.sampling_rate(p, "clearcoat_sampling_rate")?,
        })
    }

    fn principled_thin(&mut self, p: &Params) -> Result<PrincipledThin, SceneError> {
        Ok(PrincipledThin {
            base_color: self.texture_param(p, "base_color", 0.5)?,
            roughness: self.texture_param(p, "roughness", 0.5)?,
            anisotropic: self.lobe_weight(p, "anisotropic")?,
            spec_trans: self.lobe_weight(p, "spec_trans")?,
            spec_tint: self.lobe_weight(p, "spec_tint")?,
            sheen: self.lobe_weight(p, "sheen")?,
            sheen_tint: self.lobe_weight(p, "sheen_tint")?,
            flatness: self.lobe_weight(p, "flatness")?,
            diff_trans: self.lobe_weight(p, "diff_trans")?,
            eta: self.texture_param(p, "eta", 1.5)?,
            diffuse_reflectance_sampling_rate: self.sampling_rate(p, "diffuse_reflectance_sampling_rate")?,
            specular_reflectance_sampling_rate: self.sampling_rate(p, "specular_reflectance_sampling_rate")?,
            specular_transmittance_sampling_rate: self.sampling_rate(p, "specular_transmittance_sampling_rate")?,
            diffuse_transmittance_sampling_rate: self.sampling_rate(p, "diffuse_transmittance_sampling_rate")?,
        })
    }

    fn one_nested_bsdf(&mut self, p: &Params) -> Result<Bsdf, SceneError> {
        let nested = p.nested(Kind::Bsdf);
        match nested.as_slice() {
            [(b, _)] => self.bsdf_value(*b),
            _ => Err(p.loc().error(format!("{} needs exactly one nested BSDF, got {}", p.what(), nested.len()))),
        }
    }

    fn distribution(&mut self, p: &Params) -> Result<MicrofacetType, SceneError> {
        let d = match p.string("distribution", "beckmann")?.to_ascii_lowercase().as_str() {
            "beckmann" => MicrofacetType::Beckmann,
            "ggx" => MicrofacetType::Ggx,
            other => {
                let loc = p.get("distribution").map(|q| &q.loc).unwrap_or(p.loc());
                return Err(loc.error(format!("unknown distribution '{other}' (expected beckmann or ggx)")));
            }
        };
        if !p.bool("sample_visible", true)? {
            let loc = p.get("sample_visible").map(|q| q.loc.clone()).unwrap_or_else(|| p.loc().clone());
            self.warn(&loc, "sample_visible=false is ignored: visible normals are always sampled");
        }
        Ok(d)
    }

    /// `alpha`, or `alpha_u` and `alpha_v` when `anisotropic` is allowed (default 0.1).
    fn alphas(&mut self, p: &Params, anisotropic: bool) -> Result<(Texture, Texture), SceneError> {
        if anisotropic && (p.has("alpha_u") || p.has("alpha_v")) {
            if !(p.has("alpha_u") && p.has("alpha_v")) {
                return Err(p.loc().error(format!("{} needs both alpha_u and alpha_v", p.what())));
            }
            if p.has("alpha") {
                return Err(p.loc().error(format!("{}: give either alpha or alpha_u and alpha_v, not both", p.what())));
            }
            return Ok((self.texture_param(p, "alpha_u", 0.1)?, self.texture_param(p, "alpha_v", 0.1)?));
        }
        let a = self.texture_param(p, "alpha", 0.1)?;
        Ok((a.clone(), a))
    }
}

/// The name the file uses for a parameter: the snake_case one, or Mitsuba 0.6's camelCase
/// original when only that is present (both at once is an error).
fn alias(p: &Params, snake: &'static str, camel: &'static str) -> Result<&'static str, SceneError> {
    match (p.has(snake), p.has(camel)) {
        (true, true) => {
            let loc = p.get(camel).map(|q| &q.loc).unwrap_or(p.loc());
            Err(loc.error(format!("{}: give either {snake} or {camel} (its Mitsuba 0.6 name), not both", p.what())))
        }
        (false, true) => Ok(camel),
        _ => Ok(snake),
    }
}

/// An index of refraction: a number or one of Mitsuba's material names.
fn ior(p: &Params, name: &'static str, default: f32) -> Result<f32, SceneError> {
    let Some(q) = p.get(name) else { return Ok(default) };
    let v = match &q.value {
        Value::Float(f) => *f as f32,
        Value::Integer(i) => *i as f32,
        Value::String(s) => ior_by_name(s).ok_or_else(|| {
            let names: Vec<&str> = IOR_TABLE.iter().map(|(n, _)| *n).collect();
            q.loc.error(format!("unknown material '{s}' for {name} (known: {})", names.join(", ")))
        })?,
        _ => return Err(p.type_error(q, "a <float> or a material name <string>")),
    };
    if !(v > 0.0 && v.is_finite()) {
        return Err(q.loc.error(format!("{name} is {v}; expected a positive index of refraction")));
    }
    Ok(v)
}

/// A positive finite float parameter.
fn positive(p: &Params, name: &'static str, default: f32) -> Result<f32, SceneError> {
    let v = p.float(name, default)?;
    if !(v > 0.0 && v.is_finite()) {
        let loc = p.get(name).map(|q| &q.loc).unwrap_or(p.loc());
        return Err(loc.error(format!("parameter '{name}' of {} is {v}; expected a finite value > 0", p.what())));
    }
    Ok(v)
}

/// A conductor's complex IOR: `material` (default none = perfect mirror) or `eta` and `k`.
fn conductor_ior(p: &Params) -> Result<(Color, Color), SceneError> {
    let material = p.string("material", "none")?;
    if p.has("eta") || p.has("k") || material == "none" {
        if material != "none" {
            return Err(p.loc().error(format!("{}: give either (eta, k) or material, not both", p.what())));
        }
        return Ok((p.unbounded_color("eta", Color::BLACK)?, p.unbounded_color("k", Color::WHITE)?));
    }
    named_conductor(material).ok_or_else(|| {
        let loc = p.get("material").map(|q| &q.loc).unwrap_or(p.loc());
        loc.error(format!(
            "unknown conductor material '{material}' (see Mitsuba's conductor IOR list, e.g. Au, Ag, Al, Cu, Cr, none)"
        ))
    })
}
