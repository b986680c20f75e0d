//! Cameras: Mitsuba's `perspective`, `thinlens` and `orthographic`. Camera space: +z forward,
//! +y up, +x left (Mitsuba's look_at); film position (0,0) is the top-left corner of the image.
//!
//! `orthographic` (Mitsuba 3's definition): rays leave the near plane of camera space along
//! +z from the points (x, y, near_clip), x ∈ [−1, 1] and y ∈ [−1/aspect, 1/aspect] (the image's
//! right edge at x = −1), to a length of far_clip − near_clip; `to_world` may scale that
//! region (a scale of 10 in x and y gives a 20-unit-wide sensor).

mod importance;

pub use importance::CameraConnection;

use crate::geometry::Ray;
use crate::math::{warp, Transform};
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    X,
    Y,
    Diagonal,
    Smaller,
    Larger,
}

/// How film positions map to rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Projection {
    /// Through a pinhole or a thin lens (`perspective`, `thinlens`).
    #[default]
    Perspective,
    /// Parallel rays along the view direction (`orthographic`).
    Orthographic,
}

#[derive(Clone, Debug)]
pub struct Camera {
    pub to_world: Transform,
    pub projection: Projection,
    /// tan(fov_x/2) and tan(fov_y/2).
    pub tan_half: Vec2,
    pub near_clip: f32,
    pub far_clip: f32,
    /// Thin-lens parameters (aperture 0 = pinhole).
    pub aperture_radius: f32,
    pub focus_distance: f32,
    /// The rendered image: the film's crop window (the whole film without one). Every pixel
    /// loop runs over these; film positions are relative to the window's top-left corner.
    pub width: u32,
    pub height: u32,
    /// The crop window's top-left corner on the whole film (Mitsuba's `crop_offset_x/y`).
    pub crop_offset: (u32, u32),
    /// The whole film (`width`, `height` of `<film>`), which the field of view spans.
    pub full_size: (u32, u32),
    /// What the film writes (`pixel_format`, `component_format`).
    pub film_format: crate::film::FilmFormat,
}

impl Camera {
    /// `fov_deg` is measured along `axis`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        to_world: Transform,
        fov_deg: f32,
        axis: FovAxis,
        width: u32,
        height: u32,
        near_clip: f32,
        far_clip: f32,
        aperture_radius: f32,
        focus_distance: f32,
    ) -> Camera {
        let aspect = width as f32 / height as f32;
        let t = (0.5 * fov_deg.to_radians()).tan();
        let axis = match axis {
            FovAxis::Smaller => {
                if aspect > 1.0 {
                    FovAxis::Y
                } else {
                    FovAxis::X
                }
            }
            FovAxis::Larger => {
                if aspect > 1.0 {
                    FovAxis::X
                } else {
                    FovAxis::Y
                }
            }
            a => a,
        };
        let tan_half = match axis {
            FovAxis::X => Vec2::new(t, t / aspect),
            FovAxis::Y => Vec2::new(t * aspect, t),
            _ => {
                // diagonal
                let d = (1.0 + 1.0 / (aspect * aspect)).sqrt();
                let tx = t / d;
                Vec2::new(tx, tx / aspect)
            }
        };
        Camera {
            to_world,
            projection: Projection::Perspective,
            tan_half,
            near_clip,
            far_clip,
            aperture_radius,
            focus_distance,
            width,
            height,
            crop_offset: (0, 0),
            full_size: (width, height),
            film_format: crate::film::FilmFormat::default(),
        }
    }

    /// The same camera rendering only the window of `size` pixels at `offset` of its film
    /// (Mitsuba's film crop window; the caller checks that it lies inside the film).
    pub fn with_crop(mut self, offset: (u32, u32), size: (u32, u32)) -> Camera {
        self.crop_offset = offset;
        self.width = size.0;
        self.height = size.1;
        self
    }

    /// The same camera writing its film in `format`.
    pub fn with_film_format(mut self, format: crate::film::FilmFormat) -> Camera {
        self.film_format = format;
        self
    }

    /// The key of pixel (x, y) of the image for per-pixel random sequences: its index on the
    /// whole film, so that a crop window renders its pixels as the whole film does.
    #[inline]
    pub fn pixel_key(&self, x: u32, y: u32) -> u32 {
        (y + self.crop_offset.1) * self.full_size.0 + x + self.crop_offset.0
    }

    /// Mitsuba 3's `orthographic` sensor (module documentation); `to_world` may scale.
    pub fn orthographic(to_world: Transform, width: u32, height: u32, near_clip: f32, far_clip: f32) -> Camera {
        Camera {
            projection: Projection::Orthographic,
            ..Camera::new(to_world, 90.0, FovAxis::X, width, height, near_clip, far_clip, 0.0, 1.0)
        }
    }

    /// Generates a primary ray through the film position `film` (pixels, (0,0) top-left) with
    /// the lens sample `lens` in [0,1)^2.
    #[inline]
    pub fn generate_ray(&self, film: Vec2, lens: Vec2) -> Ray {
        let (fw, fh) = (self.full_size.0 as f32, self.full_size.1 as f32);
        let x = (film.x + self.crop_offset.0 as f32) / fw;
        let y = (film.y + self.crop_offset.1 as f32) / fh;
        if self.projection == Projection::Orthographic {
            let aspect = fw / fh;
            let o = self.to_world.point(Vec3::new(1.0 - 2.0 * x, (1.0 - 2.0 * y) / aspect, self.near_clip));
            let dir = self.to_world.vector(Vec3::Z).normalize();
            let len = self.far_clip - self.near_clip;
            return Ray::with_tmax(o, dir, if len > 0.0 && len.is_finite() { len } else { f32::INFINITY });
        }
        // Camera-space +x is left: the image's right edge is -x.
        let d = Vec3::new((1.0 - 2.0 * x) * self.tan_half.x, (1.0 - 2.0 * y) * self.tan_half.y, 1.0);
        let (o_cam, d_cam) = if self.aperture_radius > 0.0 {
            let p_lens = warp::square_to_uniform_disk_concentric(lens) * self.aperture_radius;
            let p_focus = d * self.focus_distance;
            let o = Vec3::new(p_lens.x, p_lens.y, 0.0);
            (o, (p_focus - o).normalize())
        } else {
            (Vec3::ZERO, d.normalize())
        };
        let inv_z = 1.0 / d_cam.z;
        let tmin = self.near_clip * inv_z;
        let o = self.to_world.point(o_cam);
        let dir = self.to_world.vector(d_cam).normalize();
        // Start at the near plane; far clip bounds tmax.
        let mut ray = Ray::with_tmax(o + dir * tmin, dir, (self.far_clip - self.near_clip) * inv_z);
        if !ray.tmax.is_finite() || ray.tmax <= 0.0 {
            ray.tmax = f32::INFINITY;
        }
        ray
    }

    /// True for a pinhole camera (perspective, aperture 0).
    #[inline]
    pub fn is_pinhole(&self) -> bool {
        self.projection == Projection::Perspective && !(self.aperture_radius > 0.0)
    }

    /// The pinhole's position in world space.
    #[inline]
    pub fn position(&self) -> Vec3 {
        self.to_world.point(Vec3::ZERO)
    }

    /// The viewing direction (camera-space +z) in world space.
    #[inline]
    pub fn forward(&self) -> Vec3 {
        self.to_world.vector(Vec3::Z).normalize()
    }

    /// Distance from the pinhole to the image plane measured in pixels: the plane on which
    /// one pixel has unit area (SmallVCM's `mImagePlaneDist`). A camera ray at angle θ to the
    /// axis then has the solid-angle density `d²/cos³θ` per unit of pixel area (pbrt-v4's
    /// `1/(A cos³θ)`), the conversion every light-path connection to the camera uses.
    #[inline]
    pub fn image_plane_dist(&self) -> f32 {
        self.full_size.0 as f32 / (2.0 * self.tan_half.x)
    }

    /// Projects the world point `p` through the pinhole: the film position (pixels, (0,0) the
    /// top-left corner of the crop window, as [`Camera::generate_ray`] takes it) and the cosine between the
    /// viewing direction and the ray to `p`. `None` behind the camera. The position may lie
    /// outside the image (callers decide how far outside they accept: a reconstruction
    /// filter reaches past the edge).
    #[inline]
    pub fn project(&self, world_to_camera: &Transform, p: Vec3) -> Option<(Vec2, f32)> {
        let q = world_to_camera.point(p);
        if !(q.z > 0.0) {
            return None;
        }
        let sx = q.x / (q.z * self.tan_half.x);
        let sy = q.y / (q.z * self.tan_half.y);
        let film = Vec2::new(
            0.5 * (1.0 - sx) * self.full_size.0 as f32 - self.crop_offset.0 as f32,
            0.5 * (1.0 - sy) * self.full_size.1 as f32 - self.crop_offset.1 as f32,
        );
        let len = q.length();
        if !film.is_finite() || !(len > 0.0) {
            return None;
        }
        Some((film, q.z / len))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Orthographic rays are parallel, start on the near plane and tile the sensor region
    /// [−1, 1] × [−1/aspect, 1/aspect] (scaled by `to_world`), the image's right edge at −x.
    #[test]
    fn orthographic_rays_are_parallel_and_cover_the_sensor() {
        let to_world = Transform::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y)
            .unwrap()
            .after(&Transform::scale(Vec3::new(2.0, 2.0, 1.0)).unwrap());
        let cam = Camera::orthographic(to_world, 40, 20, 0.5, 100.0);
        assert!(!cam.is_pinhole());
        let a = cam.generate_ray(Vec2::new(0.0, 0.0), Vec2::ZERO);
        let b = cam.generate_ray(Vec2::new(40.0, 20.0), Vec2::ZERO);
        assert!((a.d - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6 && (b.d - a.d).length() < 1e-6);
        // Camera +x is world -x here (looking down -z with +y up): the top-left corner is at
        // camera (1, 1/aspect) = world (-2, 1) scaled, on the near plane z = 5 - 0.5.
        assert!((a.o - Vec3::new(-2.0, 1.0, 4.5)).length() < 1e-5, "{}", a.o);
        assert!((b.o - Vec3::new(2.0, -1.0, 4.5)).length() < 1e-5, "{}", b.o);
        assert!((a.tmax - 99.5).abs() < 1e-3);
    }

    /// A crop window's rays are the whole film's rays through the same film positions, and
    /// `project` and `pixel_key` agree with the whole film's.
    #[test]
    fn crop_window_is_a_window_of_the_whole_film() {
        let to_world = Transform::look_at(Vec3::new(0.3, -4.0, 0.2), Vec3::new(0.0, 1.0, -0.1), Vec3::Z).unwrap();
        for ortho in [false, true] {
            let full = if ortho {
                Camera::orthographic(to_world, 40, 30, 0.1, 100.0)
            } else {
                Camera::new(to_world, 50.0, FovAxis::X, 40, 30, 0.1, 100.0, 0.0, 1.0)
            };
            let crop = full.clone().with_crop((7, 11), (13, 5));
            assert_eq!((crop.width, crop.height), (13, 5));
            let film = Vec2::new(2.25, 3.5);
            let (a, b) =
                (crop.generate_ray(film, Vec2::ZERO), full.generate_ray(film + Vec2::new(7.0, 11.0), Vec2::ZERO));
            assert!((a.o - b.o).length() < 1e-5 && (a.d - b.d).length() < 1e-6, "ortho {ortho}");
            assert_eq!(crop.pixel_key(2, 3), full.pixel_key(9, 14));
            assert_eq!(crop.image_plane_dist(), full.image_plane_dist());
            if !ortho {
                let w2c = full.to_world.inverse();
                let p = b.o + b.d * 3.0;
                let (fc, _) = crop.project(&w2c, p).unwrap();
                let (ff, _) = full.project(&w2c, p).unwrap();
                assert!((fc + Vec2::new(7.0, 11.0) - ff).length() < 1e-3 && (fc - film).length() < 1e-3);
            }
        }
    }

    /// `project` inverts `generate_ray` for a pinhole (film position and cos θ), for every fov
    /// axis and aspect, and `image_plane_dist` is where a pixel has unit area.
    #[test]
    fn project_inverts_generate_ray() {
        let to_world = Transform::look_at(Vec3::new(0.3, -4.0, 0.2), Vec3::new(0.0, 1.0, -0.1), Vec3::Z).unwrap();
        for (axis, w, h) in [(FovAxis::X, 64, 48), (FovAxis::Y, 40, 64), (FovAxis::Diagonal, 33, 17)] {
            let cam = Camera::new(to_world, 45.0, axis, w, h, 1e-3, 1e4, 0.0, 1.0);
            let w2c = cam.to_world.inverse();
            for film in [Vec2::new(0.5, 0.5), Vec2::new(w as f32 - 0.2, 3.7), Vec2::new(w as f32 * 0.5, h as f32 * 0.5)]
            {
                let ray = cam.generate_ray(film, Vec2::ZERO);
                let p = ray.o + ray.d * 2.5;
                let (back, cos) = cam.project(&w2c, p).unwrap();
                assert!((back - film).length() < 1e-3, "{axis:?}: {film} -> {back}");
                assert!((cos - cam.forward().dot(ray.d)).abs() < 1e-5);
            }
            // Unit pixel area at the image-plane distance: tan_half · d = half the image in pixels.
            let d = cam.image_plane_dist();
            assert!((cam.tan_half.x * d - 0.5 * w as f32).abs() < 1e-3);
            assert!((cam.tan_half.y * d - 0.5 * h as f32).abs() < 1e-3);
            assert!(cam.project(&w2c, cam.position() - cam.forward()).is_none(), "behind the camera");
        }
    }
}
