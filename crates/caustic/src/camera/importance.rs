//! Camera importance: what light paths need to end on the camera (light tracing, BDPT's t = 1
//! technique, VCM), and the density of a camera ray that their MIS weights compare against.
//!
//! For every sensor caustic has, the importance W_e of a ray is proportional to the density
//! with which [`Camera::generate_ray`] samples it (pbrt-v4's `PerspectiveCamera::We` and
//! `PDF_We`: both are 1 / (A cos⁴θ), with A the image area at unit distance): so one factor
//! serves both, [`CameraConnection::factor`]. Units are pixels (a pixel has unit area on the
//! film), as SmallVCM's `mImagePlaneDist`.
//!
//! * **Pinhole** (`perspective`, or `thinlens` with aperture 0): the vertex connects to the
//!   camera's position; factor = d²/cos³θ with d the image-plane distance in pixels, the
//!   solid-angle density per unit pixel area. The vertex's area density is factor · |cos_y| / r².
//! * **Thin lens** (`thinlens`): a point on the lens is sampled uniformly (the same density
//!   as camera rays use, so it cancels in every MIS ratio), the film position is where the
//!   ray from that lens point through the vertex crosses the focal plane, seen through the
//!   lens centre. pbrt-v4's `SampleWi` divides W_e = 1/(A_lens A cos⁴θ) by the lens point's
//!   solid-angle density r² / (|cos θ| A_lens): the lens area cancels and the factor is the
//!   pinhole's, d²/cos³θ, with r the distance to the lens point.
//! * **Orthographic**: rays are parallel, so a vertex connects only along −forward, to its
//!   projection on the sensor (as next-event estimation connects to a directional light:
//!   one direction, not a delta *pair*). Camera rays sample sensor points uniformly, 1/s² per
//!   unit of sensor area for a pixel of area s²; parallel projection makes the vertex's area
//!   density |cos_y|/s². So factor = 1/s² and the "squared distance" is 1. The first segment's
//!   length does not enter the MIS quantities (the sensor, like a light at infinity in
//!   SmallVCM, is handled in the measure of the projection): [`Camera::ray_density`] says so.
//!   Mitsuba 3's `orthographic` sensor does not implement `sample_direction` (its `ptracer`
//!   cannot render through it); the connection here is exact.
//!
//! Points closer than the near clip plane or beyond the far one are not seen by camera rays
//! and get no connection.

use super::{Camera, Projection};
use crate::math::{warp, Transform};
use glam::{Vec2, Vec3};

/// A light-path vertex joined to the camera.
#[derive(Clone, Copy, Debug)]
pub struct CameraConnection {
    /// Film position (pixels, (0,0) the top-left corner); may lie outside the image (a
    /// reconstruction filter reaches past the edge: the caller decides).
    pub film: Vec2,
    /// The camera end of the connection in world space: the pinhole, the lens point, or the
    /// vertex's projection on an orthographic sensor.
    pub p: Vec3,
    /// Unit direction from the vertex towards `p`.
    pub dir: Vec3,
    /// Squared distance to `p` (1 for an orthographic sensor, whose factor is per area).
    pub dist2: f32,
    /// W_e · |cos at the camera| per unit pixel area, before 1/`dist2`: the contribution is
    /// β · f · factor / dist2, and the camera samples the vertex with the area density
    /// factor · |cos_y| / dist2 (module documentation).
    pub factor: f32,
}

impl Camera {
    /// Whether [`Camera::connect`] uses its lens sample (a thin lens with an aperture):
    /// callers draw one only then, so the pinhole's sample streams stay as they were.
    #[inline]
    pub fn needs_lens_sample(&self) -> bool {
        self.projection == Projection::Perspective && self.aperture_radius > 0.0
    }

    /// Joins the world point `p` to the camera (module documentation); `u_lens` picks the
    /// lens point of a thin lens. `None` when no camera ray can reach `p` (behind the camera,
    /// outside the clip range).
    #[inline]
    pub fn connect(&self, world_to_camera: &Transform, p: Vec3, u_lens: Vec2) -> Option<CameraConnection> {
        let q = world_to_camera.point(p);
        if !(q.z > self.near_clip) || !(q.z < self.far_clip) {
            return None;
        }
        match self.projection {
            Projection::Orthographic => {
                let aspect = self.width as f32 / self.height as f32;
                let film =
                    Vec2::new(0.5 * (1.0 - q.x) * self.width as f32, 0.5 * (1.0 - q.y * aspect) * self.height as f32);
                if !film.is_finite() {
                    return None;
                }
                let sensor = self.to_world.point(Vec3::new(q.x, q.y, self.near_clip));
                Some(CameraConnection {
                    film,
                    p: sensor,
                    dir: -self.forward(),
                    dist2: 1.0,
                    factor: self.pixels_per_area(),
                })
            }
            Projection::Perspective if self.aperture_radius > 0.0 => {
                let lens = warp::square_to_uniform_disk_concentric(u_lens) * self.aperture_radius;
                let lens = Vec3::new(lens.x, lens.y, 0.0);
                let d = q - lens;
                if !(d.z > 0.0) {
                    return None;
                }
                // Where the ray from the lens point through p crosses the focal plane, seen
                // through the lens centre (the inverse of `generate_ray`).
                let focus = lens + d * (self.focus_distance / d.z);
                let sx = focus.x / (self.focus_distance * self.tan_half.x);
                let sy = focus.y / (self.focus_distance * self.tan_half.y);
                let film = Vec2::new(0.5 * (1.0 - sx) * self.width as f32, 0.5 * (1.0 - sy) * self.height as f32);
                let cos_cam = d.z / d.length();
                let p_lens = self.to_world.point(lens);
                self.perspective_connection(film, cos_cam, p_lens, p)
            }
            Projection::Perspective => {
                let (film, cos_cam) = self.project(world_to_camera, p)?;
                self.perspective_connection(film, cos_cam, self.position(), p)
            }
        }
    }

    #[inline]
    fn perspective_connection(&self, film: Vec2, cos_cam: f32, cam_p: Vec3, p: Vec3) -> Option<CameraConnection> {
        let to = cam_p - p;
        let dist2 = to.length_squared();
        if !film.is_finite() || !(dist2 > 0.0) || !(cos_cam > 0.0) {
            return None;
        }
        let dir = to / dist2.sqrt();
        let image_dist = self.image_plane_dist() / cos_cam;
        Some(CameraConnection { film, p: cam_p, dir, dist2, factor: image_dist * image_dist / cos_cam })
    }

    /// The density with which camera rays sample the direction `dir` (world space, unit) per
    /// unit pixel area: solid angle for a perspective camera (d²/cos³θ, whatever the lens
    /// point), per unit sensor area for an orthographic one (1/s²); and whether the first
    /// segment's squared length converts it to the area measure of the first hit (perspective:
    /// yes; orthographic: no, its density is already per area). `None` for a direction no
    /// camera ray has.
    #[inline]
    pub fn ray_density(&self, dir: Vec3) -> Option<(f32, bool)> {
        match self.projection {
            Projection::Orthographic => Some((self.pixels_per_area(), false)),
            Projection::Perspective => {
                let cos_cam = self.forward().dot(dir);
                if !(cos_cam > 0.0) {
                    return None;
                }
                let image_dist = self.image_plane_dist() / cos_cam;
                Some((image_dist * image_dist / cos_cam, true))
            }
        }
    }

    /// Orthographic sensor: pixels per unit of world area on the sensor (1/s²). The sensor is
    /// [−1, 1] × [−1/aspect, 1/aspect] in camera space, mapped by `to_world`.
    #[inline]
    fn pixels_per_area(&self) -> f32 {
        let aspect = self.width as f32 / self.height as f32;
        let area = self.to_world.vector(Vec3::X).cross(self.to_world.vector(Vec3::Y)).length() * 4.0 / aspect;
        (self.width * self.height) as f32 / area
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::FovAxis;

    fn cameras() -> Vec<Camera> {
        let to_world = Transform::look_at(Vec3::new(0.3, -4.0, 0.2), Vec3::new(0.0, 1.0, -0.1), Vec3::Z).unwrap();
        let scaled = to_world.after(&Transform::scale(Vec3::new(1.5, 1.5, 1.0)).unwrap());
        vec![
            Camera::new(to_world, 45.0, FovAxis::X, 40, 30, 1e-3, 1e4, 0.0, 1.0),
            Camera::new(to_world, 45.0, FovAxis::Y, 40, 30, 1e-3, 1e4, 0.3, 3.0),
            Camera::orthographic(scaled, 40, 30, 0.5, 100.0),
        ]
    }

    /// `connect` inverts `generate_ray`: a point on a camera ray (the lens point the ray left)
    /// projects to the ray's film position, and the connection's direction is the ray's
    /// reversed.
    #[test]
    fn connect_inverts_generate_ray() {
        for cam in cameras() {
            let w2c = cam.to_world.inverse();
            for (film, lens) in
                [(Vec2::new(3.5, 4.5), Vec2::new(0.2, 0.7)), (Vec2::new(37.2, 21.0), Vec2::new(0.9, 0.1))]
            {
                let ray = cam.generate_ray(film, lens);
                let p = ray.o + ray.d * 2.5;
                let c = cam.connect(&w2c, p, lens).unwrap();
                assert!((c.film - film).length() < 2e-3, "{:?}: {film} -> {}", cam.projection, c.film);
                assert!((c.dir + ray.d).length() < 1e-4, "{:?}: {} vs {}", cam.projection, c.dir, ray.d);
                let (density, finite) = cam.ray_density(ray.d).unwrap();
                assert!((density - c.factor).abs() <= 1e-4 * density, "W_e ∝ pdf: {density} vs {}", c.factor);
                assert_eq!(finite, cam.projection == Projection::Perspective);
            }
            assert!(cam.connect(&w2c, cam.position() - cam.forward(), Vec2::splat(0.5)).is_none(), "behind");
        }
    }

    /// The density integrates to the image: over the film's pixels (unit area each), 1 / factor
    /// is the solid angle (perspective) or sensor area (orthographic) of one pixel, so summing
    /// it over a fine grid of film positions gives the image's solid angle / the sensor's area.
    #[test]
    fn density_integrates_to_the_image() {
        for cam in cameras() {
            let n = 200;
            let (w, h) = (cam.width as f32, cam.height as f32);
            let mut total = 0.0f64;
            for j in 0..n {
                for i in 0..n {
                    let film = Vec2::new((i as f32 + 0.5) / n as f32 * w, (j as f32 + 0.5) / n as f32 * h);
                    let ray = cam.generate_ray(film, Vec2::splat(0.5));
                    let (d, _) = cam.ray_density(ray.d).unwrap();
                    total += (w * h) as f64 / (n * n) as f64 / d as f64;
                }
            }
            let expected = match cam.projection {
                // ∫ dω over the image = 4 · atan(tx ty / sqrt(1 + tx² + ty²)) for a rectangle.
                Projection::Perspective => {
                    let (tx, ty) = (cam.tan_half.x as f64, cam.tan_half.y as f64);
                    4.0 * (tx * ty / (1.0 + tx * tx + ty * ty).sqrt()).atan()
                }
                Projection::Orthographic => 1.5 * 1.5 * 4.0 / (w / h) as f64,
            };
            assert!((total - expected).abs() < 1e-3 * expected, "{:?}: {total} vs {expected}", cam.projection);
        }
    }
}
