//! Volumes and the heterogeneous medium of the XML builder: `<volume type="constvolume">`,
//! `<volume type="gridvolume">` (parameters in `medium/volume.rs`) and the
//! `heterogeneous`-specific parameters of `<medium type="heterogeneous">` (sigma_t, albedo,
//! scale; `medium/heterogeneous.rs`).

// `!(x >= 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::build::Builder;
use super::tree::{Kind, Params, Value};
use crate::math::{Color, SpectrumRole};
use crate::medium::heterogeneous::Heterogeneous;
use crate::medium::volume::{FilterType, Volume, VolumeGrid, WrapMode};
use crate::scene::SceneError;
use std::sync::Arc;

/// What a volume parameter must hold.
#[cfg_attr(not(test), allow(dead_code))] // until the medium loader calls heterogeneous_medium
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Range {
    /// An extinction: finite, ≥ 0.
    NonNegative,
    /// An albedo: in [0, 1].
    Unit,
}

impl<'t> Builder<'t> {
    /// The `heterogeneous`-specific part of `<medium type="heterogeneous">`: `sigma_t` (1),
    /// `albedo` (0.75), `scale` (1), each volume a float, `<rgb>`/`<spectrum>` (a
    /// `constvolume`, Mitsuba's `get_volume`) or a nested/referenced `<volume>`. The medium
    /// loader reads what every medium takes (`phase`, `sample_emitters`) and calls
    /// [`Params::finish`].
    #[cfg_attr(not(test), allow(dead_code))] // the medium loader (issue 16 merge) calls it
    pub(super) fn heterogeneous_medium(&mut self, p: &Params) -> Result<Heterogeneous, SceneError> {
        let sigma_t = self.volume_param(p, "sigma_t", 1.0, Range::NonNegative)?;
        let albedo = self.volume_param(p, "albedo", 0.75, Range::Unit)?;
        let scale = p.float("scale", 1.0)?;
        if !(scale >= 0.0) {
            let loc = p.get("scale").map(|q| &q.loc).unwrap_or(p.loc());
            return Err(loc.error(format!("scale of {} is {scale}; expected a finite value ≥ 0", p.what())));
        }
        // Mitsuba's shortcut for grey extinction (σ_s/σ_t weights instead of spectral
        // tracking): the same expectation, so nothing to switch here.
        p.bool("has_spectral_extinction", true)?;
        Ok(Heterogeneous::new(sigma_t, albedo, scale))
    }

    /// A volume parameter of a medium, checked against `range` (Mitsuba 3's `get_volume`, for
    /// both medium types: a float, a bounded `<rgb>`/`<spectrum>` as a `constvolume`, or a
    /// `<volume>`).
    pub(super) fn volume_param(
        &mut self,
        p: &Params,
        name: &'static str,
        default: f32,
        range: Range,
    ) -> Result<Arc<Volume>, SceneError> {
        let Some(prop) = p.get(name) else {
            return Ok(Arc::new(Volume::constant(Color::splat(default), &crate::math::Transform::IDENTITY)));
        };
        let vol = match &prop.value {
            Value::Object(o) if self.tree.objects[*o].kind == Kind::Volume => self.volume_object(*o)?,
            Value::Object(o) if self.tree.objects[*o].kind == Kind::Texture => {
                return Err(prop.loc.error(format!(
                    "parameter '{name}' of {}: a <texture> as a volume is not supported (Mitsuba evaluates it at uv = (0, 0)); use <volume type=\"constvolume\"> or <volume type=\"gridvolume\">",
                    p.what()
                )))
            }
            Value::Rgb(c) if c.max_component() > 1.0 || c.min_component() < 0.0 => {
                // Mitsuba 3 reads an <rgb> here as a reflectance (get_texture, bounded).
                return Err(prop.loc.error(format!(
                    "parameter '{name}' of {} is the <rgb> ({}, {}, {}): Mitsuba 3 reads an <rgb> here as a reflectance, in [0, 1]; write larger values with the medium's 'scale' or as <volume type=\"constvolume\"><rgb name=\"value\" value=\"…\"/></volume>",
                    p.what(),
                    c.r,
                    c.g,
                    c.b
                )));
            }
            v => match v.color(SpectrumRole::Reflectance) {
                Some(c) => {
                    if !c.is_finite() {
                        return Err(prop.loc.error(format!("parameter '{name}' of {} is not finite", p.what())));
                    }
                    Arc::new(Volume::constant(c, &crate::math::Transform::IDENTITY))
                }
                None => return Err(p.type_error(prop, "a <float>, <rgb>, <spectrum> or <volume>")),
            },
        };
        let (lo, hi) = (vol.min(), vol.max());
        let bad = match range {
            Range::NonNegative => !(lo >= 0.0),
            Range::Unit => !(lo >= 0.0) || !(hi <= 1.0),
        };
        if bad {
            let expected = if range == Range::Unit { "values in [0, 1]" } else { "values ≥ 0" };
            return Err(prop.loc.error(format!(
                "parameter '{name}' of {} holds values in [{lo}, {hi}]; a {} expects {expected}",
                p.what(),
                if range == Range::Unit { "single-scattering albedo" } else { "extinction coefficient" }
            )));
        }
        Ok(vol)
    }

    /// A `<volume>` object (cached: a referenced grid is read once).
    pub(super) fn volume_object(&mut self, o: usize) -> Result<Arc<Volume>, SceneError> {
        if let Some(v) = self.volumes.get(&o) {
            return Ok(v.clone());
        }
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let vol = match obj.ty.as_str() {
            "constvolume" => {
                let value = match p.get("value") {
                    None => Color::splat(1.0),
                    Some(prop) => match prop.value.color(SpectrumRole::Unbounded) {
                        Some(c) => {
                            if !c.is_finite() {
                                return Err(prop.loc.error("constvolume value must be finite"));
                            }
                            c
                        }
                        None => return Err(p.type_error(prop, "a <float>, <rgb> or <spectrum>")),
                    },
                };
                let to_world = p.transform("to_world")?;
                p.finish()?;
                Volume::constant(value, &to_world)
            }
            "gridvolume" => {
                let (file, floc) = p.string_required("filename")?;
                let choice =
                    |name: &'static str, default: &'static str, options: &[&str]| -> Result<usize, SceneError> {
                        let v = p.string(name, default)?;
                        options.iter().position(|o| *o == v).ok_or_else(|| {
                            p.get(name).map(|q| &q.loc).unwrap_or(&obj.loc).error(format!(
                                "unknown {name} '{v}' (expected {})",
                                options.iter().map(|o| format!("'{o}'")).collect::<Vec<_>>().join(", ")
                            ))
                        })
                    };
                let filter = [FilterType::Trilinear, FilterType::Nearest]
                    [choice("filter_type", "trilinear", &["trilinear", "nearest"])?];
                let wrap = [WrapMode::Clamp, WrapMode::Repeat, WrapMode::Mirror]
                    [choice("wrap_mode", "clamp", &["clamp", "repeat", "mirror"])?];
                // RGB variants: no spectral upsampling to disable; CUDA interpolation switch.
                p.bool("raw", false)?;
                p.bool("accel", true)?;
                let use_grid_bbox = p.bool("use_grid_bbox", false)?;
                let max_value = p.float_opt("max_value")?;
                let to_world = p.transform("to_world")?;
                p.finish()?;
                let path = floc.resolve(file, &self.search_dirs());
                self.note_file(&path);
                let grid = VolumeGrid::read(&path).map_err(|e| floc.error(e.to_string()))?;
                Volume::grid(grid, filter, wrap, &to_world, use_grid_bbox, max_value)
                    .map_err(|e| floc.error(format!("{}: {e}", path.display())))?
            }
            other => {
                return Err(obj
                    .loc
                    .error(format!("unknown volume type '{other}' (supported: constvolume, gridvolume)")))
            }
        };
        let vol = Arc::new(vol);
        self.volumes.insert(o, vol.clone());
        Ok(vol)
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse;
    use super::*;
    use crate::medium::volume::VolumeGrid;
    use glam::Vec3;
    use std::path::{Path, PathBuf};

    fn dir() -> PathBuf {
        let d = std::env::temp_dir().join(format!("caustic-volumes-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// Builds the heterogeneous part of the object with id "m" (any element: the parser of
    /// this branch does not know `<medium>` yet, and the builder does not look at the kind).
    fn hetero(body: &str) -> Result<Heterogeneous, SceneError> {
        let xml = format!("<scene version=\"3.0.0\"><bsdf type=\"heterogeneous\" id=\"m\">{body}</bsdf></scene>");
        let d = dir();
        let parsed = parse::parse(&xml, Path::new("test.xml"), &d, &[])?;
        let mut b = Builder::new(&parsed.tree, &d, Vec::new());
        let o = parsed.tree.ids["m"];
        let p = Params::new(&parsed.tree, o);
        let m = b.heterogeneous_medium(&p)?;
        p.finish()?;
        Ok(m)
    }

    fn write_grid(name: &str, channels: u32, value: f32) -> PathBuf {
        let g = VolumeGrid {
            res: [2, 2, 2],
            channels,
            bbox_min: Vec3::ZERO,
            bbox_max: Vec3::ONE,
            data: vec![value; 8 * channels as usize],
        };
        let path = dir().join(name);
        g.write(&path).unwrap();
        path
    }

    #[test]
    fn heterogeneous_from_volumes_and_shorthands() {
        let f = write_grid("ok.vol", 1, 2.0);
        let m = hetero(&format!(
            "<volume type=\"gridvolume\" name=\"sigma_t\"><string name=\"filename\" value=\"{}\"/><string name=\"filter_type\" value=\"nearest\"/></volume>\
             <rgb name=\"albedo\" value=\"0.9, 0.5, 0.2\"/><float name=\"scale\" value=\"3\"/>",
            f.display()
        ))
        .unwrap();
        let p = Vec3::splat(0.5);
        assert_eq!(m.sigma_t(p), Color::splat(6.0));
        assert_eq!(m.albedo(p), Color::new(0.9, 0.5, 0.2));
        // Defaults: sigma_t 1, albedo 0.75; constvolume with an unbounded rgb.
        let m = hetero("").unwrap();
        assert_eq!((m.sigma_t(p), m.albedo(p)), (Color::splat(1.0), Color::splat(0.75)));
        let m =
            hetero("<volume type=\"constvolume\" name=\"sigma_t\"><rgb name=\"value\" value=\"4, 2, 1\"/></volume>")
                .unwrap();
        assert_eq!(m.sigma_t(p), Color::new(4.0, 2.0, 1.0));
    }

    #[test]
    fn bad_volumes_are_named_errors() {
        let e = |body: &str| hetero(body).unwrap_err().to_string();
        assert!(e("<float name=\"sigma_t\" value=\"-1\"/>").contains("values ≥ 0"));
        assert!(e("<float name=\"albedo\" value=\"1.5\"/>").contains("in [0, 1]"));
        assert!(e("<rgb name=\"sigma_t\" value=\"2, 1, 1\"/>").contains("constvolume"));
        assert!(e("<float name=\"scale\" value=\"-2\"/>").contains("scale"));
        let missing = dir().join("nope.vol");
        let m = e(&format!(
            "<volume type=\"gridvolume\" name=\"sigma_t\"><string name=\"filename\" value=\"{}\"/></volume>",
            missing.display()
        ));
        assert!(m.contains("nope.vol") && m.contains("cannot read"), "{m}");
        // Truncated: the error names the file.
        let f = write_grid("trunc.vol", 1, 1.0);
        let b = std::fs::read(&f).unwrap();
        std::fs::write(&f, &b[..b.len() - 1]).unwrap();
        let m = e(&format!(
            "<volume type=\"gridvolume\" name=\"sigma_t\"><string name=\"filename\" value=\"{}\"/></volume>",
            f.display()
        ));
        assert!(m.contains("trunc.vol") && m.contains("truncated"), "{m}");
        let f = write_grid("albedo.vol", 3, 1.2);
        let m = e(&format!(
            "<volume type=\"gridvolume\" name=\"albedo\"><string name=\"filename\" value=\"{}\"/></volume>",
            f.display()
        ));
        assert!(m.contains("single-scattering albedo"), "{m}");
        let f = write_grid("maxv.vol", 1, 3.0);
        let m = e(&format!(
            "<volume type=\"gridvolume\" name=\"sigma_t\"><string name=\"filename\" value=\"{}\"/><float name=\"max_value\" value=\"1\"/></volume>",
            f.display()
        ));
        assert!(m.contains("majorant below the density"), "{m}");
        assert!(e("<volume type=\"gridvolume\" name=\"sigma_t\"><string name=\"filename\" value=\"x.vol\"/><string name=\"wrap_mode\" value=\"edge\"/></volume>").contains("unknown wrap_mode"));
        assert!(e("<volume type=\"perlin\" name=\"sigma_t\"/>").contains("unknown volume type"));
        assert!(e("<volume type=\"constvolume\" name=\"sigma_t\"><float name=\"valu\" value=\"1\"/></volume>")
            .contains("unknown parameter 'valu'"));
    }
}
