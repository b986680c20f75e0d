//! `<sensor>`, `<film>`, `<rfilter>` and `<sampler>` elements of the XML builder.

use super::build::Builder;
use super::tree::{Kind, Params};
use crate::camera::{Camera, FovAxis};
use crate::film::{ComponentFormat, FilmFormat, Filter, PixelFormat};
use crate::geometry::Aabb;
use crate::math::{Mat3, SamplerKind, SamplerSpec, Transform};
use crate::scene::SceneError;
use glam::Vec3;

/// Largest accepted film (pixels); larger requests are errors instead of failed allocations.
const MAX_FILM_PIXELS: u64 = 1 << 26;

/// What a `<sensor>` gives the scene.
pub(super) struct SensorParts {
    pub(super) camera: Camera,
    pub(super) filter: Filter,
    pub(super) spp: u32,
    pub(super) seed: u64,
    pub(super) sampler: SamplerSpec,
    /// The medium the sensor sits in (a nested or referenced `<medium>`).
    pub(super) medium: Option<u32>,
}

impl<'t> Builder<'t> {
    pub(super) fn sensor(&mut self, o: usize) -> Result<SensorParts, SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let (thin, ortho) = match obj.ty.as_str() {
            "perspective" => (false, false),
            "thinlens" => (true, false),
            "orthographic" => (false, true),
            other => {
                return Err(obj
                    .loc
                    .error(format!("unknown sensor type '{other}' (supported: perspective, thinlens, orthographic)")))
            }
        };
        let to_world = p.transform("to_world")?;
        let l = Mat3::from_mat4(to_world.m);
        // An orthographic sensor's to_world scales its sensor region (Mitsuba's definition).
        if !ortho && [l.x_axis, l.y_axis, l.z_axis].iter().any(|c| (c.length() - 1.0).abs() > 1e-3) {
            let loc = p.get("to_world").map(|q| &q.loc).unwrap_or(&obj.loc);
            return Err(loc.error("scale factors in the camera-to-world transform are not allowed (as in Mitsuba)"));
        }
        let (width, height, filter, crop, format) = match p.nested_one(Kind::Film)? {
            Some((f, _)) => self.film(f)?,
            None => (768, 576, Filter::Gaussian { stddev: 0.5 }, None, FilmFormat::default()),
        };
        let crop_to = |c: Camera| {
            let c = c.with_film_format(format);
            match crop {
                Some((offset, size)) => c.with_crop(offset, size),
                None => c,
            }
        };
        let (spp, seed, sampler) = match p.nested_one(Kind::Sampler)? {
            Some((s, _)) => self.sampler(s)?,
            None => (4, 0, SamplerSpec::INDEPENDENT),
        };
        let aspect = width as f32 / height as f32;
        if ortho {
            let (near, far) = Self::clip_planes(&p)?;
            if !(l.determinant().abs() > 1e-12) {
                return Err(obj.loc.error("the orthographic sensor's to_world is singular"));
            }
            self.shutter_and_srf(&p)?;
            let medium = self.sensor_medium(&p)?;
            let camera = crop_to(Camera::orthographic(to_world, width, height, near, far));
            p.finish()?;
            return Ok(SensorParts { camera, filter, spp, seed, sampler, medium });
        }
        let (fov, axis) = match (p.has("fov"), p.has("focal_length")) {
            (true, true) => return Err(obj.loc.error("give either fov or focal_length, not both")),
            (true, false) => {
                let fov = p.float("fov", 45.0)?;
                let axis_s = p.string("fov_axis", "x")?;
                let axis = fov_axis(axis_s).ok_or_else(|| {
                    p.get("fov_axis")
                        .map(|q| &q.loc)
                        .unwrap_or(&obj.loc)
                        .error(format!("unknown fov_axis '{axis_s}' (expected x, y, diagonal, smaller or larger)"))
                })?;
                (fov, axis)
            }
            (false, _) => {
                // Mitsuba: focal length on a 36 × 24 mm film, as a diagonal field of view.
                let s = p.string("focal_length", "50mm")?;
                let v: f32 = s.trim().trim_end_matches("mm").trim().parse().map_err(|_| {
                    p.get("focal_length")
                        .map(|q| &q.loc)
                        .unwrap_or(&obj.loc)
                        .error(format!("cannot parse focal_length '{s}' (expected e.g. \"50mm\")"))
                })?;
                if !(v > 0.0 && v.is_finite()) {
                    return Err(obj.loc.error(format!("focal_length is {v}; expected a positive value")));
                }
                if p.has("fov_axis") {
                    p.string("fov_axis", "x")?;
                    self.warn(&obj.loc, "fov_axis is ignored when focal_length is given (the diagonal is used)");
                }
                (2.0 * ((36.0f32 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * v)).atan().to_degrees(), FovAxis::Diagonal)
            }
        };
        if !(fov > 0.0 && fov < 180.0) {
            return Err(p
                .get("fov")
                .map(|q| &q.loc)
                .unwrap_or(&obj.loc)
                .error(format!("fov is {fov}; expected a value in (0, 180) degrees")));
        }
        let (near, far) = Self::clip_planes(&p)?;
        let focus = p.float("focus_distance", far)?;
        let aperture = if thin {
            let a = p
                .float_opt("aperture_radius")?
                .ok_or_else(|| obj.loc.error("<sensor type=\"thinlens\"> needs an aperture_radius"))?;
            if !(a >= 0.0) {
                return Err(obj.loc.error(format!("aperture_radius is {a}; expected a non-negative value")));
            }
            if !(focus > 0.0) {
                return Err(obj.loc.error(format!("focus_distance is {focus}; expected a positive value")));
            }
            a
        } else {
            0.0
        };
        for k in ["principal_point_offset_x", "principal_point_offset_y"] {
            let k: &'static str = k;
            if p.float(k, 0.0)? != 0.0 {
                return Err(p.get(k).map(|q| &q.loc).unwrap_or(&obj.loc).error(format!("{k} is not supported yet")));
            }
        }
        self.shutter_and_srf(&p)?;
        let _ = aspect;
        let medium = self.sensor_medium(&p)?;
        let camera = crop_to(Camera::new(to_world, fov, axis, width, height, near, far, aperture, focus));
        p.finish()?;
        Ok(SensorParts { camera, filter, spp, seed, sampler, medium })
    }

    /// `near_clip` (0.01) and `far_clip` (10⁴), checked.
    fn clip_planes(p: &Params) -> Result<(f32, f32), SceneError> {
        let near = p.float("near_clip", 0.01)?;
        let far = p.float("far_clip", 10000.0)?;
        if !(near > 0.0) {
            return Err(p.loc().error(format!("near_clip is {near}; it must be greater than zero")));
        }
        if !(near < far) {
            return Err(p.loc().error(format!("near_clip ({near}) must be smaller than far_clip ({far})")));
        }
        Ok((near, far))
    }

    /// The sensor parameters caustic reads but does not model: a shutter interval (motion
    /// blur: a warning) and a sensor response function (an error).
    fn shutter_and_srf(&mut self, p: &Params) -> Result<(), SceneError> {
        let open = p.float("shutter_open", 0.0)?;
        let close = p.float("shutter_close", 0.0)?;
        if close > open {
            let loc = p.loc().clone();
            self.warn(&loc, "motion blur is not supported; shutter_open/shutter_close are ignored");
        }
        if let Some(q) = p.get("srf") {
            return Err(q.loc.error("sensor response functions (srf) are not supported"));
        }
        Ok(())
    }

    /// Mitsuba's fallback when a scene has no sensor: a 45° perspective camera on −z of the
    /// scene's bounding box, looking along +z at the whole scene.
    pub(super) fn default_sensor(&mut self) -> SensorParts {
        let mut bounds = Aabb::EMPTY;
        for s in &self.shapes {
            bounds = bounds.union(&s.bounds());
        }
        let root = self.tree.root().loc.clone();
        self.warn(&root, "the scene has no <sensor>; using a 45° perspective camera that sees the whole scene");
        let (to_world, near, far, focus) = if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
            (Transform::IDENTITY, 0.01, 10000.0, 10000.0)
        } else {
            let c = bounds.center();
            let ext = bounds.extent();
            let m = ext.max_element().max(1e-3);
            let distance = m / (2.0 * 22.5f32.to_radians().tan());
            (
                Transform::translate(Vec3::new(c.x, c.y, bounds.min.z - distance)),
                distance / 100.0,
                m * 5.0 + distance,
                distance + ext.z / 2.0,
            )
        };
        let camera = Camera::new(to_world, 45.0, FovAxis::X, 768, 576, near, far, 0.0, focus);
        SensorParts {
            camera,
            filter: Filter::Gaussian { stddev: 0.5 },
            spp: 4,
            seed: 0,
            sampler: SamplerSpec::INDEPENDENT,
            medium: None,
        }
    }

    /// `<film type="hdrfilm">`: width, height, the crop window (`crop_offset_x/y`, 0, and
    /// `crop_width/height`, the film size, as Mitsuba 3, which also rejects a window past the
    /// film's edge): the image is the window, rendered as
    /// that part of the whole film), the reconstruction filter and the output format
    /// (`pixel_format`, `component_format`: [`crate::image_io::format`]).
    #[allow(clippy::type_complexity)]
    pub(super) fn film(
        &mut self,
        o: usize,
    ) -> Result<(u32, u32, Filter, Option<((u32, u32), (u32, u32))>, FilmFormat), SceneError> {
        let obj = &self.tree.objects[o];
        if obj.ty != "hdrfilm" {
            return Err(obj.loc.error(format!("unknown film type '{}' (supported: hdrfilm)", obj.ty)));
        }
        let p = Params::new(self.tree, o);
        let width = p.int("width", 768)?;
        let height = p.int("height", 576)?;
        for (k, v) in [("width", width), ("height", height)] {
            if !(1..=1 << 20).contains(&v) {
                let loc = p.get(k).map(|q| &q.loc).unwrap_or(&obj.loc);
                return Err(loc.error(format!("film {k} is {v}; expected at least 1 (film is {width}x{height})")));
            }
        }
        if width as u64 * height as u64 > MAX_FILM_PIXELS {
            return Err(obj
                .loc
                .error(format!("film {width}x{height} is too large (at most {MAX_FILM_PIXELS} pixels)")));
        }
        let ox = p.int_in("crop_offset_x", 0, 0, width - 1)?;
        let oy = p.int_in("crop_offset_y", 0, 0, height - 1)?;
        let cw = p.int_in("crop_width", width, 1, width)?;
        let ch = p.int_in("crop_height", height, 1, height)?;
        if ox + cw > width || oy + ch > height {
            return Err(obj.loc.error(format!(
                "invalid crop window: crop_offset ({ox}, {oy}) + crop size ({cw}, {ch}) exceeds the film ({width}x{height})"
            )));
        }
        let crop = (ox, oy, cw, ch) != (0, 0, width, height);
        let crop = crop.then_some(((ox as u32, oy as u32), (cw as u32, ch as u32)));
        self.ignored_format(&p, "file_format", &["openexr", "exr"])?;
        let mut format = FilmFormat::default();
        if let Some((v, l)) = p.string_opt("pixel_format")? {
            format.pixel = PixelFormat::parse(v).ok_or_else(|| {
                l.error(format!("unknown pixel_format '{v}' (expected one of {})", PixelFormat::NAMES))
            })?;
        }
        if let Some((v, l)) = p.string_opt("component_format")? {
            format.component = ComponentFormat::parse(v).ok_or_else(|| {
                l.error(if v.eq_ignore_ascii_case("uint32") {
                    format!("component_format '{v}' is not supported (expected float16 or float32)")
                } else {
                    format!("unknown component_format '{v}' (expected float16 or float32)")
                })
            })?;
        }
        let filter = match p.nested_one(Kind::Rfilter)? {
            Some((f, _)) => self.rfilter(f)?,
            None => Filter::Gaussian { stddev: 0.5 },
        };
        // Mitsuba's sample_border: samples in a border of ⌈radius − 0.5⌉ pixels around the film
        // (or crop window) reach the edge pixels through the filter. None for the box filter.
        if p.bool("sample_border", false)? && filter.radius() > 0.5 {
            let border = (filter.radius() - 0.5).ceil();
            self.warn(
                p.get("sample_border").map(|q| &q.loc).unwrap_or(&obj.loc),
                format!(
                    "sample_border is not supported: camera samples stay inside the image, so the {border} pixel(s) \
                     along each edge average only the part of their filter footprint inside it (Mitsuba's default)"
                ),
            );
        }
        if p.bool("compensate", false)? {
            self.warn(&obj.loc, "compensate is not supported; ignored");
        }
        p.finish()?;
        Ok((width as u32, height as u32, filter, crop, format))
    }

    /// Film output settings caustic does not use: silent for the usual values, else a warning.
    pub(super) fn ignored_format(&mut self, p: &Params, k: &'static str, silent: &[&str]) -> Result<(), SceneError> {
        if let Some((v, l)) = p.string_opt(k)? {
            if !silent.contains(&v.to_ascii_lowercase().as_str()) {
                self.warn(l, format!("{k} '{v}' is ignored: caustic writes RGB float images in the format of the output file's extension"));
            }
        }
        Ok(())
    }

    pub(super) fn rfilter(&mut self, o: usize) -> Result<Filter, SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        // The film splats to at most 16 pixels per axis: radius ≤ 7.5.
        let f = match obj.ty.as_str() {
            "box" => Filter::Box,
            "gaussian" => {
                let s = p.float("stddev", 0.5)?;
                if !(s > 0.0 && 4.0 * s <= 7.5) {
                    return Err(obj.loc.error(format!("gaussian stddev is {s}; expected a value in (0, 1.875]")));
                }
                Filter::Gaussian { stddev: s }
            }
            "tent" => {
                let r = p.float("radius", 1.0)?;
                if !(r > 0.0 && r <= 7.5) {
                    return Err(obj.loc.error(format!("tent radius is {r}; expected a value in (0, 7.5]")));
                }
                Filter::Tent { radius: r }
            }
            other => {
                return Err(obj.loc.error(format!("unknown rfilter type '{other}' (supported: box, gaussian, tent)")))
            }
        };
        p.finish()?;
        Ok(f)
    }

    /// A `<sampler>`: sample count (rounded as Mitsuba 3 rounds it for the pattern, with a
    /// warning), seed and pattern.
    pub(super) fn sampler(&mut self, o: usize) -> Result<(u32, u64, SamplerSpec), SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let kind = match obj.ty.as_str() {
            "independent" => SamplerKind::Independent,
            "stratified" => SamplerKind::Stratified,
            "multijitter" => SamplerKind::Multijitter,
            "orthogonal" => SamplerKind::Orthogonal,
            "ldsampler" => SamplerKind::LowDiscrepancy,
            "sobol" => SamplerKind::Sobol,
            other => {
                return Err(obj.loc.error(format!(
                    "unknown sampler type '{other}' (supported: independent, stratified, multijitter, orthogonal, ldsampler, sobol)"
                )))
            }
        };
        let jitter = match kind {
            SamplerKind::Stratified | SamplerKind::Multijitter | SamplerKind::Orthogonal => p.bool("jitter", true)?,
            _ => true,
        };
        if kind == SamplerKind::Orthogonal {
            let strength = p.int("strength", 2)?;
            if strength != 2 {
                return Err(obj.loc.error(format!(
                    "orthogonal sampler 'strength' {strength} is not supported (only 2, Bose's construction)"
                )));
            }
        }
        let spp = p.int_in("sample_count", 4, 1, u32::MAX as i64)? as u32;
        let seed = p.int_in("seed", 0, 0, i64::MAX)? as u64;
        p.finish()?;
        let spec = SamplerSpec { kind, jitter };
        let rounded = if kind == SamplerKind::Independent { spp } else { spec.pattern(spp).rounded_count() };
        if rounded != spp {
            let what = match kind {
                SamplerKind::Stratified => "a square",
                SamplerKind::Multijitter => "x·y with y = floor(sqrt(n))",
                SamplerKind::Orthogonal => "the square of a prime",
                _ => "a square power of two",
            };
            let loc = obj.loc.clone();
            self.warn(
                &loc,
                format!("sampler '{}' sample_count {spp} rounded to {rounded} ({what}), as Mitsuba 3 does", obj.ty),
            );
        }
        Ok((rounded, seed, spec))
    }
}

fn fov_axis(s: &str) -> Option<FovAxis> {
    Some(match s.to_ascii_lowercase().as_str() {
        "x" => FovAxis::X,
        "y" => FovAxis::Y,
        "diagonal" => FovAxis::Diagonal,
        "smaller" => FovAxis::Smaller,
        "larger" => FovAxis::Larger,
        _ => return None,
    })
}
