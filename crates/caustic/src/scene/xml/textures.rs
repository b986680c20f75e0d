//! Textures of the XML builder: texture parameters, `<texture>` objects, bitmaps.

use super::build::Builder;
use super::tree::{Kind, Loc, Params, Value};
use crate::image_io::read_image;
use crate::math::SpectrumRole;
use crate::scene::SceneError;
use crate::texture::{Bitmap, Checkerboard, Texture};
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

    /// A `<texture type="bitmap">` as a bitmap (also for normal maps).
    pub(super) fn bitmap_texture(&mut self, o: usize) -> Result<Arc<Bitmap>, SceneError> {
        let obj = &self.tree.objects[o];
        if obj.ty != "bitmap" {
            return Err(obj.loc.error(format!("unknown texture type '{}' (supported: bitmap, checkerboard)", obj.ty)));
        }
        let p = Params::new(self.tree, o);
        let (file, floc) = p.string_required("filename")?;
        let raw = p.bool("raw", false)?;
        match p.string("filter_type", "bilinear")? {
            "bilinear" => {}
            "nearest" => self.warn(&obj.loc, "filter_type 'nearest' is not supported; using bilinear filtering"),
            other => {
                return Err(p
                    .get("filter_type")
                    .map(|q| &q.loc)
                    .unwrap_or(&obj.loc)
                    .error(format!("unknown filter_type '{other}' (expected bilinear or nearest)")))
            }
        }
        match p.string("wrap_mode", "repeat")? {
            "repeat" => {}
            m @ ("mirror" | "clamp") => self.warn(&obj.loc, format!("wrap_mode '{m}' is not supported; using repeat")),
            other => {
                return Err(p
                    .get("wrap_mode")
                    .map(|q| &q.loc)
                    .unwrap_or(&obj.loc)
                    .error(format!("unknown wrap_mode '{other}' (expected repeat, mirror or clamp)")))
            }
        }
        if let Some(q) = p.get("to_uv") {
            return Err(q.loc.error("to_uv on bitmap textures is not supported yet"));
        }
        p.finish()?;
        let path = floc.resolve(file, &self.search_dirs());
        self.note_file(&path);
        self.load_bitmap(&path, raw, floc)
    }

    pub(super) fn load_bitmap(&mut self, path: &Path, raw: bool, loc: &Loc) -> Result<Arc<Bitmap>, SceneError> {
        let key = (path.to_path_buf(), raw);
        if let Some(b) = self.bitmaps.get(&key) {
            return Ok(b.clone());
        }
        let b = Arc::new(read_image(path, raw).map_err(|e| loc.error(format!("cannot load image: {e}")))?);
        self.bitmaps.insert(key, b.clone());
        Ok(b)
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
