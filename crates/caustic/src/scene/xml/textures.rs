//! Textures of the XML builder: texture parameters, `<texture>` objects, bitmaps.

use super::build::Builder;
use super::tree::{Kind, Loc, Params, Value};
use crate::image_io::read_image_with_depth;
use crate::math::{Color, SpectrumRole};
use crate::scene::SceneError;
use crate::shape::Geometry;
use crate::texture::bitmap::{FilterType, Sampling, SourceDepth, StorageFormat, WrapMode};
use crate::texture::mesh_attribute::BoundAttribute;
use crate::texture::{Bitmap, Checkerboard, MeshAttributeTexture, Texture};
use std::path::Path;
use std::sync::Arc;

impl<'t> Builder<'t> {
    /// A spectrum-or-texture parameter: a number, `<rgb>`, `<spectrum>` or nested/referenced
    /// `<texture>`; `default` when absent. A spectrum is reduced to RGB as a reflectance
    /// (Mitsuba's `get_texture`).
    pub(super) fn texture_param(
        &mut self,
        p: &Params,
        name: &'static str,
        default: f32,
    ) -> Result<Texture, SceneError> {
        self.texture_param_as(p, name, default, SpectrumRole::Reflectance)
    }

    /// [`Builder::texture_param`] with the spectrum reduced for `role`: an emitter's radiance
    /// is [`SpectrumRole::Emission`] (Mitsuba's `get_emissive_texture`), a roughness or an
    /// index of refraction [`SpectrumRole::Unbounded`] (`get_unbounded_texture`).
    pub(super) fn texture_param_as(
        &mut self,
        p: &Params,
        name: &'static str,
        default: f32,
        role: SpectrumRole,
    ) -> Result<Texture, SceneError> {
        let Some(prop) = p.get(name) else { return Ok(Texture::constant(default)) };
        let c = match prop.value.color(role) {
            Some(c) => c,
            None => match prop.value {
                Value::Object(o) if self.tree.objects[o].kind == Kind::Texture => return self.texture_object(o),
                _ => return Err(p.type_error(prop, "a <float>, <rgb>, <spectrum> or <texture>")),
            },
        };
        p.check_color(prop, c)?;
        Ok(Texture::Constant(c))
    }

    pub(super) fn texture_object(&mut self, o: usize) -> Result<Texture, SceneError> {
        if let Some(t) = self.textures.get(&o) {
            return Ok(t.clone());
        }
        let t = if self.tree.objects[o].ty == "checkerboard" {
            self.enter(o)?;
            let t = self.checkerboard(o);
            self.leave();
            t?
        } else if self.tree.objects[o].ty == "mesh_attribute" {
            self.mesh_attribute(o)?
        } else if self.tree.objects[o].ty == "rawconstant" {
            Texture::Constant(self.rawconstant(o)?)
        } else {
            Texture::Bitmap(self.bitmap_texture(o)?)
        };
        self.textures.insert(o, t.clone());
        Ok(t)
    }

    /// `<texture type="checkerboard">`: color0 (0.4), color1 (0.2), each a value or a texture,
    /// and to_uv.
    fn checkerboard(&mut self, o: usize) -> Result<Texture, SceneError> {
        let p = Params::new(self.tree, o);
        let color0 = self.texture_param(&p, "color0", 0.4)?;
        let color1 = self.texture_param(&p, "color1", 0.2)?;
        let m = p.transform("to_uv")?.m;
        p.finish()?;
        let to_uv = [m.x_axis.x, m.y_axis.x, m.w_axis.x, m.x_axis.y, m.y_axis.y, m.w_axis.y];
        Ok(Texture::Checkerboard(Arc::new(Checkerboard { color0, color1, to_uv })))
    }

    /// Mitsuba 3's `rawconstant` (src/spectra/rawconstant.cpp): `value`, a float or a
    /// `<vector>`, returned as it is (no colour conversion; finite values, negative allowed).
    fn rawconstant(&mut self, o: usize) -> Result<Color, SceneError> {
        let p = Params::new(self.tree, o);
        let obj = &self.tree.objects[o];
        let prop = p.get("value").ok_or_else(|| obj.loc.error("rawconstant needs a value (<float> or <vector>)"))?;
        let c = match prop.value {
            Value::Float(f) => Color::splat(f as f32),
            Value::Integer(i) => Color::splat(i as f32),
            Value::Vector(v) | Value::Point(v) => Color::new(v.x, v.y, v.z),
            _ => return Err(p.type_error(prop, "a <float> or <vector>")),
        };
        if ![c.r, c.g, c.b].iter().all(|v| v.is_finite()) {
            return Err(prop.loc.error("rawconstant value must be finite"));
        }
        p.finish()?;
        Ok(c)
    }

    /// `<texture type="mesh_attribute">`: name ("vertex_…" or "face_…") and scale (1); bound to
    /// the shapes' attributes when the scene is complete ([`Builder::bind_mesh_attributes`]).
    fn mesh_attribute(&mut self, o: usize) -> Result<Texture, SceneError> {
        let p = Params::new(self.tree, o);
        let (name, nloc) = p.string_required("name")?;
        if !name.starts_with("vertex_") && !name.starts_with("face_") {
            return Err(
                nloc.error(format!("invalid mesh attribute name '{name}': it must start with 'vertex_' or 'face_'"))
            );
        }
        let scale = p.float("scale", 1.0)?;
        if !scale.is_finite() {
            return Err(p.get("scale").map(|q| &q.loc).unwrap_or(p.loc()).error("scale must be finite"));
        }
        p.finish()?;
        let t = Arc::new(MeshAttributeTexture::new(name.to_string(), scale));
        self.mesh_attribute_textures.push((t.clone(), nloc.clone()));
        Ok(Texture::MeshAttribute(t))
    }

    /// Gives every `mesh_attribute` texture the attribute of each shape that has it; a
    /// texture whose attribute no mesh of the scene has is an error (a misspelt name).
    pub(super) fn bind_mesh_attributes(&mut self) -> Result<(), SceneError> {
        for (t, loc) in std::mem::take(&mut self.mesh_attribute_textures) {
            let mut any = false;
            let per_shape = self
                .shapes
                .iter()
                .map(|s| match &s.geometry {
                    Geometry::Mesh(m) => m.attribute(&t.name).map(|a| {
                        any = true;
                        BoundAttribute {
                            attribute: a.clone(),
                            indices: Arc::new(m.indices.clone()),
                            positions: Arc::new(m.positions.clone()),
                        }
                    }),
                    _ => None,
                })
                .collect();
            if !any {
                let mut names: Vec<&str> = self
                    .shapes
                    .iter()
                    .filter_map(|s| match &s.geometry {
                        Geometry::Mesh(m) => Some(m.attributes.iter().map(|a| a.name.as_str())),
                        _ => None,
                    })
                    .flatten()
                    .collect();
                names.sort();
                names.dedup();
                let have = if names.is_empty() {
                    "no mesh has attributes".to_string()
                } else {
                    format!("attributes present: {}", names.join(", "))
                };
                return Err(loc.error(format!("no mesh in the scene has the attribute '{}' ({have})", t.name)));
            }
            t.bind(per_shape);
        }
        Ok(())
    }

    /// A `<texture type="bitmap">` as a bitmap (also for normal maps); parameters in
    /// `texture/bitmap.rs`.
    pub(super) fn bitmap_texture(&mut self, o: usize) -> Result<Arc<Bitmap>, SceneError> {
        let obj = &self.tree.objects[o];
        if obj.ty == "rawconstant" {
            // A constant as a 1×1 bitmap: the same value at every uv (e.g. a constant normal map).
            return Ok(Arc::new(Bitmap::new(1, 1, vec![self.rawconstant(o)?])));
        }
        if obj.ty != "bitmap" {
            return Err(obj.loc.error(format!(
                "unknown texture type '{}' (supported: bitmap, checkerboard, mesh_attribute, rawconstant)",
                obj.ty
            )));
        }
        let p = Params::new(self.tree, o);
        let (file, floc) = p.string_required("filename")?;
        let raw = p.bool("raw", false)?;
        let choice = |name: &'static str, default: &'static str, options: &[&str]| -> Result<usize, SceneError> {
            let v = p.string(name, default)?;
            options.iter().position(|o| *o == v).ok_or_else(|| {
                p.get(name).map(|q| &q.loc).unwrap_or(&obj.loc).error(format!(
                    "unknown {name} '{v}' (expected {})",
                    options.iter().map(|o| format!("'{o}'")).collect::<Vec<_>>().join(", ")
                ))
            })
        };
        let filter =
            [FilterType::Bilinear, FilterType::Nearest][choice("filter_type", "bilinear", &["bilinear", "nearest"])?];
        let wrap = [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp]
            [choice("wrap_mode", "repeat", &["repeat", "mirror", "clamp"])?];
        let format = [
            StorageFormat::Auto,
            StorageFormat::Variant,
            StorageFormat::Float16,
            StorageFormat::Float16,
            StorageFormat::UInt8,
        ][choice("format", "auto", &["auto", "variant", "float16", "fp16", "uint8"])?];
        // Mitsuba's CUDA hardware interpolation switch: nothing to switch here.
        p.bool("accel", true)?;
        let m = p.transform("to_uv")?.m;
        p.finish()?;
        let to_uv = [m.x_axis.x, m.y_axis.x, m.w_axis.x, m.x_axis.y, m.y_axis.y, m.w_axis.y];
        let path = floc.resolve(file, &self.search_dirs());
        self.note_file(&path);
        let (base, depth) = self.load_bitmap_with_depth(&path, raw, floc)?;
        let srgb = !raw && depth != SourceDepth::Float;
        let stored = Bitmap::clone(&base).stored_as(format, depth, srgb);
        Ok(Arc::new(stored.with_sampling(Sampling { filter, wrap, to_uv })))
    }

    pub(super) fn load_bitmap(&mut self, path: &Path, raw: bool, loc: &Loc) -> Result<Arc<Bitmap>, SceneError> {
        self.load_bitmap_with_depth(path, raw, loc).map(|(b, _)| b)
    }

    /// An image file as linear texels (cached per file and `raw`), and the depth it stored.
    fn load_bitmap_with_depth(
        &mut self,
        path: &Path,
        raw: bool,
        loc: &Loc,
    ) -> Result<(Arc<Bitmap>, SourceDepth), SceneError> {
        let key = (path.to_path_buf(), raw);
        if let Some(b) = self.bitmaps.get(&key) {
            return Ok(b.clone());
        }
        let (b, depth) = read_image_with_depth(path, raw).map_err(|e| loc.error(format!("cannot load image: {e}")))?;
        let entry = (Arc::new(b), depth);
        self.bitmaps.insert(key, entry.clone());
        Ok(entry)
    }

    // -----------------------------------------------------------------------------------------
    // Emitters
    // -----------------------------------------------------------------------------------------

    pub(super) fn sampling_weight(&mut self, p: &Params) -> Result<(), SceneError> {
        let w = p.float("sampling_weight", 1.0)?;
        if w != 1.0 {
            self.warn(p.loc(), "sampling_weight is ignored: lights are chosen in proportion to their power");
        }
        Ok(())
    }
}
