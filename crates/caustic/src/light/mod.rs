//! Lights: a closed enum. Every light supports
//! * next-event estimation: [`Light::sample_li`] (solid-angle pdf, for MIS) and [`Light::pdf_li`];
//! * emission sampling for light paths and photons: [`Light::sample_emission`], which returns a
//!   ray leaving the light with its positional and directional densities and the weight
//!   Le·|cos θ| / (pdf_pos · pdf_dir) (the flux carried by one sample, before dividing by the
//!   number of samples and by the light selection probability);
//! * [`Light::power`], the total emitted flux (for light selection proportional to power).

pub mod bounds;
pub mod envmap;
pub mod projector;
pub mod sampler;
pub mod spot;

pub use bounds::Receiver;
pub use envmap::Envmap;
pub use projector::Projector;
pub use sampler::LightSampler;
pub use spot::SpotLight;

use crate::geometry::Ray;
use crate::math::{warp, Color, Frame, INV_4PI, PI};
use crate::shape::Shape;
use crate::texture::{TexPoint, Texture};
use glam::{Vec2, Vec3};

/// Result of sampling a light from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the reference point towards the light.
    pub wi: Vec3,
    /// Distance to the light point (infinite for environment and directional lights).
    pub dist: f32,
    /// The sampled point on the light (meaningful only when `dist` is finite).
    pub p: Vec3,
    /// Surface normal at `p` (zero for point and spot lights and lights at infinity): the
    /// shadow ray's far end is offset along it ([`crate::scene::Scene::occluded_light`]).
    pub n: Vec3,
    /// Emitted radiance arriving along -wi (intensity / dist² for point lights).
    pub radiance: Color,
    /// Solid-angle density (1 for delta lights by convention).
    pub pdf: f32,
    /// Delta in position or direction: cannot be hit by BSDF sampling.
    pub is_delta: bool,
}

/// A ray leaving a light.
#[derive(Clone, Copy, Debug)]
pub struct EmissionSample {
    pub ray: Ray,
    /// Surface normal at the origin (zero for point and spot lights).
    pub n: Vec3,
    /// Le·|cos θ| / (pdf_pos · pdf_dir).
    pub weight: Color,
    pub pdf_pos: f32,
    pub pdf_dir: f32,
    pub delta_pos: bool,
    pub delta_dir: bool,
}

#[derive(Clone, Debug)]
pub struct AreaLight {
    /// Index of the emitting shape.
    pub shape: u32,
    pub radiance: Texture,
}

#[derive(Clone, Debug)]
pub struct PointLight {
    pub position: Vec3,
    pub intensity: Color,
}

#[derive(Clone, Debug)]
pub struct DirectionalLight {
    /// Direction the light travels (unit).
    pub direction: Vec3,
    pub irradiance: Color,
    pub scene_center: Vec3,
    pub scene_radius: f32,
}

#[derive(Clone, Debug)]
pub struct ConstantLight {
    pub radiance: Color,
    pub scene_center: Vec3,
    pub scene_radius: f32,
}

#[derive(Clone, Debug)]
pub enum Light {
    Area(AreaLight),
    Point(PointLight),
    Spot(SpotLight),
    Directional(DirectionalLight),
    Constant(ConstantLight),
    Envmap(Envmap),
    Projector(Projector),
}

/// Ray for an infinitely distant light: origin on a disk of the scene's bounding radius,
/// perpendicular to the direction of travel `d`, in front of the scene.
#[inline]
fn infinite_emission_origin(center: Vec3, radius: f32, d: Vec3, u: Vec2) -> Vec3 {
    let frame = Frame::from_normal(d);
    let disk = warp::square_to_uniform_disk_concentric(u) * radius;
    center - d * radius + frame.s * disk.x + frame.t * disk.y
}

impl Light {
    /// Called once the scene bounds are known.
    pub fn set_scene_bounds(&mut self, center: Vec3, radius: f32) {
        let radius = radius.max(1e-4);
        match self {
            Light::Directional(l) => {
                l.scene_center = center;
                l.scene_radius = radius;
            }
            Light::Constant(l) => {
                l.scene_center = center;
                l.scene_radius = radius;
            }
            Light::Envmap(l) => l.set_scene_bounds(center, radius),
            _ => {}
        }
    }

    /// True for lights at infinity (hit by rays that escape the scene).
    #[inline]
    pub fn is_infinite(&self) -> bool {
        matches!(self, Light::Constant(_) | Light::Envmap(_) | Light::Directional(_))
    }

    /// True when the light cannot be hit by a ray (delta position or direction).
    #[inline]
    pub fn is_delta(&self) -> bool {
        matches!(self, Light::Point(_) | Light::Spot(_) | Light::Projector(_) | Light::Directional(_))
    }

    /// The position of a light at a point (point, spot, projector), None for the others.
    #[inline]
    pub fn delta_position(&self) -> Option<Vec3> {
        match self {
            Light::Point(l) => Some(l.position),
            Light::Spot(l) => Some(l.position),
            Light::Projector(l) => Some(l.position),
            _ => None,
        }
    }

    /// Radiant intensity of a light at a point along the world direction `d` (unit, away
    /// from the light); black for the other lights.
    #[inline]
    pub fn intensity_towards(&self, d: Vec3) -> Color {
        match self {
            Light::Point(l) => l.intensity,
            Light::Spot(l) => l.intensity_towards(d),
            Light::Projector(l) => l.intensity_towards(d),
            _ => Color::BLACK,
        }
    }

    /// Solid-angle density with which [`Light::sample_emission`] of a light at a point emits
    /// along `d`; 0 for the other lights.
    #[inline]
    pub fn pdf_emission_direction(&self, d: Vec3) -> f32 {
        match self {
            Light::Point(_) => warp::uniform_sphere_pdf(),
            Light::Spot(l) => warp::uniform_cone_pdf(l.frame.to_local(d), l.cos_cutoff),
            Light::Projector(l) => l.pdf_direction(d),
            _ => 0.0,
        }
    }

    /// Samples a direction towards the light from `ref_p`.
    #[inline]
    pub fn sample_li(&self, shapes: &[Shape], ref_p: Vec3, u: Vec2) -> Option<LightSample> {
        match self {
            Light::Area(l) => {
                let shape = &shapes[l.shape as usize];
                let ds = shape.sample_direction(ref_p, u)?;
                // One-sided: emits on the side of the (possibly flipped) normal.
                if ds.n.dot(-ds.d) <= 0.0 {
                    return None;
                }
                let radiance = l.radiance.eval(ds.tex_point(l.shape));
                Some(LightSample { wi: ds.d, dist: ds.dist, p: ds.p, n: ds.n, radiance, pdf: ds.pdf, is_delta: false })
            }
            Light::Point(l) => delta_point_sample(l.position, ref_p, |_, d2| Some(l.intensity / d2)),
            Light::Spot(l) => delta_point_sample(l.position, ref_p, |wi, d2| {
                (l.falloff(l.frame.to_local(-wi)) > 0.0).then(|| l.emitted(-wi, d2))
            }),
            Light::Projector(l) => delta_point_sample(l.position, ref_p, |wi, d2| {
                let intensity = l.intensity_towards(-wi);
                (!intensity.is_black()).then(|| intensity / d2)
            }),
            Light::Directional(l) => Some(LightSample {
                wi: -l.direction,
                dist: f32::INFINITY,
                p: Vec3::ZERO,
                n: Vec3::ZERO,
                radiance: l.irradiance,
                pdf: 1.0,
                is_delta: true,
            }),
            Light::Constant(l) => {
                let wi = warp::square_to_uniform_sphere(u);
                Some(LightSample {
                    wi,
                    dist: f32::INFINITY,
                    p: Vec3::ZERO,
                    n: Vec3::ZERO,
                    radiance: l.radiance,
                    pdf: INV_4PI,
                    is_delta: false,
                })
            }
            Light::Envmap(l) => l.sample_li(u),
        }
    }

    /// Solid-angle pdf that [`Light::sample_li`] from `ref_p` yields the point `p` (normal `n`)
    /// on an area light, or the direction `wi` for infinite lights.
    #[inline]
    pub fn pdf_li(&self, shapes: &[Shape], ref_p: Vec3, p: Vec3, n: Vec3, wi: Vec3) -> f32 {
        match self {
            Light::Area(l) => {
                if n.dot(wi) >= 0.0 {
                    return 0.0; // back side does not emit
                }
                shapes[l.shape as usize].pdf_direction(ref_p, p, n)
            }
            Light::Constant(_) => INV_4PI,
            Light::Envmap(l) => l.pdf_li(wi),
            _ => 0.0,
        }
    }

    /// Radiance emitted by an area light at a surface point with normal `n`, looked up at `at`
    /// (a hit, or a sample's [`crate::shape::PositionSample::tex_point`]: uv and, for
    /// `mesh_attribute`, the triangle), towards the direction `w` (pointing away from the light).
    #[inline]
    pub fn radiance_area(&self, n: Vec3, at: impl Into<TexPoint>, w: Vec3) -> Color {
        match self {
            Light::Area(l) if n.dot(w) > 0.0 => l.radiance.eval(at),
            _ => Color::BLACK,
        }
    }

    /// Radiance of an infinite light seen along the ray direction `d` (escaping the scene).
    #[inline]
    pub fn radiance_infinite(&self, d: Vec3) -> Color {
        match self {
            Light::Constant(l) => l.radiance,
            Light::Envmap(l) => l.radiance(d),
            _ => Color::BLACK,
        }
    }

    /// Samples a ray leaving the light (for light tracing and photon emission).
    pub fn sample_emission(&self, shapes: &[Shape], u_pos: Vec2, u_dir: Vec2) -> Option<EmissionSample> {
        match self {
            Light::Area(l) => {
                let shape = &shapes[l.shape as usize];
                let ps = shape.sample_position(u_pos);
                let local = warp::square_to_cosine_hemisphere(u_dir);
                let pdf_dir = warp::cosine_hemisphere_pdf(local);
                if !(ps.pdf > 0.0) || !(pdf_dir > 0.0) {
                    return None;
                }
                let frame = Frame::from_normal(ps.n);
                let d = frame.to_world(local);
                let le = l.radiance.eval(ps.tex_point(l.shape));
                // Le cosθ / (pdf_pos · cosθ/π) = Le · π · A
                let weight = le * (local.z / (ps.pdf * pdf_dir));
                let o = crate::geometry::offset_ray_origin(ps.p, ps.n, d);
                Some(EmissionSample {
                    ray: Ray::new(o, d),
                    n: ps.n,
                    weight,
                    pdf_pos: ps.pdf,
                    pdf_dir,
                    delta_pos: false,
                    delta_dir: false,
                })
            }
            Light::Point(l) => {
                let d = warp::square_to_uniform_sphere(u_dir);
                Some(EmissionSample {
                    ray: Ray::new(l.position, d),
                    n: Vec3::ZERO,
                    weight: l.intensity / INV_4PI,
                    pdf_pos: 1.0,
                    pdf_dir: INV_4PI,
                    delta_pos: true,
                    delta_dir: false,
                })
            }
            Light::Spot(l) => {
                let local = warp::square_to_uniform_cone(u_dir, l.cos_cutoff);
                let pdf_dir = warp::uniform_cone_pdf(local, l.cos_cutoff);
                if !(pdf_dir > 0.0) {
                    return None;
                }
                let d = l.frame.to_world(local);
                Some(EmissionSample {
                    ray: Ray::new(l.position, d),
                    n: Vec3::ZERO,
                    weight: l.emitted(d, pdf_dir),
                    pdf_pos: 1.0,
                    pdf_dir,
                    delta_pos: true,
                    delta_dir: false,
                })
            }
            Light::Directional(l) => {
                let d = l.direction;
                let o = infinite_emission_origin(l.scene_center, l.scene_radius, d, u_pos);
                let pdf_pos = 1.0 / (PI * l.scene_radius * l.scene_radius);
                Some(EmissionSample {
                    ray: Ray::new(o, d),
                    n: d,
                    weight: l.irradiance / pdf_pos,
                    pdf_pos,
                    pdf_dir: 1.0,
                    delta_pos: false,
                    delta_dir: true,
                })
            }
            Light::Constant(l) => {
                // Direction of travel is uniform; radiance arriving along -d is L.
                let d = -warp::square_to_uniform_sphere(u_dir);
                let o = infinite_emission_origin(l.scene_center, l.scene_radius, d, u_pos);
                let pdf_pos = 1.0 / (PI * l.scene_radius * l.scene_radius);
                let pdf_dir = INV_4PI;
                Some(EmissionSample {
                    ray: Ray::new(o, d),
                    n: d,
                    weight: l.radiance / (pdf_pos * pdf_dir),
                    pdf_pos,
                    pdf_dir,
                    delta_pos: false,
                    delta_dir: false,
                })
            }
            Light::Envmap(l) => l.sample_emission(u_pos, u_dir),
            Light::Projector(l) => l.sample_emission(u_dir),
        }
    }

    /// Total emitted flux.
    pub fn power(&self, shapes: &[Shape]) -> Color {
        match self {
            Light::Area(l) => l.radiance.mean() * (PI * shapes[l.shape as usize].surface_area()),
            Light::Point(l) => l.intensity * (4.0 * PI),
            Light::Spot(l) => l.power(),
            Light::Projector(l) => l.power(),
            Light::Directional(l) => l.irradiance * (PI * l.scene_radius * l.scene_radius),
            Light::Constant(l) => l.radiance * (4.0 * PI * PI * l.scene_radius * l.scene_radius),
            Light::Envmap(l) => l.power(),
        }
    }
}

/// The sample of a light at the point `position` (point, spot, projector) seen from `ref_p`:
/// the direction and distance to it, and the radiance `radiance(wi, d²)` gives (None: nothing
/// reaches `ref_p`, e.g. outside a spot's cone).
#[inline]
fn delta_point_sample(
    position: Vec3,
    ref_p: Vec3,
    radiance: impl FnOnce(Vec3, f32) -> Option<Color>,
) -> Option<LightSample> {
    let to = position - ref_p;
    let d2 = to.length_squared();
    if !(d2 > 0.0) {
        return None;
    }
    let dist = d2.sqrt();
    let wi = to / dist;
    let radiance = radiance(wi, d2)?;
    Some(LightSample { wi, dist, p: position, n: Vec3::ZERO, radiance, pdf: 1.0, is_delta: true })
}
