//! `null` — a completely invisible surface (as Mitsuba 3's `null`): light passes straight
//! through, `wo = −wi` with weight 1 in both transport modes, flagged `NULL |
//! DELTA_TRANSMISSION`; eval and pdf are 0.
//!
//! | parameter | type | default | meaning |
//! |-----------|------|---------|---------|
//! | (none)    |      |         |         |
//!
//! A shape with this BSDF, no emitter and no medium (`interior`/`exterior`) is left out of the
//! scene's accelerator altogether ([`crate::scene::Scene::new`]): camera paths, light paths,
//! photons, shadow rays and bidirectional connections all pass it without a vertex, so it
//! counts no bounce and blocks no shadow ray (as Mitsuba 3's `volpath` treats a null surface;
//! Mitsuba's plain `path` counts it as a bounce and lets it block shadow rays, which gives the
//! same image when the depth is not limited). The BSDF itself still answers as a pass-through
//! for code that meets it directly. One that bounds a medium stays in the accelerator as an
//! index-matched boundary: the medium-aware walk crosses it (without a vertex for `volpath` and
//! photons) and shadow rays pass it (`transport::visibility::transmittance_in`).

use super::{BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug, Default)]
pub struct Null;

impl Null {
    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::NULL | BsdfFlags::DELTA_TRANSMISSION
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, _si: &SurfaceInteraction, _wo: Vec3) -> Color {
        Color::BLACK
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, _si: &SurfaceInteraction, _wo: Vec3) -> f32 {
        0.0
    }

    #[inline]
    pub fn sample(&self, _mode: TransportMode, si: &SurfaceInteraction, _u1: f32, _u2: Vec2) -> Option<LocalSample> {
        Some(LocalSample { wo: -si.wi, pdf: 1.0, weight: Color::WHITE, eta: 1.0, flags: self.flags() })
    }
}
