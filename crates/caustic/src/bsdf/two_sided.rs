//! `twosided` — makes one-sided BSDFs two-sided (as Mitsuba 3's `twosided`): the front BSDF is
//! used when `wi` is above the shading surface, the back BSDF (the same one if only one is
//! given) below it, with both directions mirrored through the surface plane (z → −z).
//!
//! | parameter | type | default | meaning |
//! |-----------|------|---------|---------|
//! | (bsdf)    | bsdf | —       | one nested BSDF for both sides, or two: front then back |

use super::{Bsdf, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct TwoSided {
    pub front: Box<Bsdf>,
    pub back: Box<Bsdf>,
}

#[inline]
fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl TwoSided {
    pub fn new(front: Bsdf, back: Bsdf) -> TwoSided {
        TwoSided { front: Box::new(front), back: Box::new(back) }
    }

    /// The same BSDF on both sides.
    pub fn single(bsdf: Bsdf) -> TwoSided {
        TwoSided::new(bsdf.clone(), bsdf)
    }

    pub fn flags(&self) -> BsdfFlags {
        self.front.flags() | self.back.flags()
    }

    /// The interaction as the back BSDF sees it (wi mirrored to the front side).
    #[inline]
    fn mirrored(si: &SurfaceInteraction) -> SurfaceInteraction {
        let mut s = *si;
        s.wi = flip_z(si.wi);
        s
    }

    #[inline]
    pub fn eval(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        if si.wi.z > 0.0 {
            self.front.eval_local(mode, si, wo)
        } else if si.wi.z < 0.0 {
            self.back.eval_local(mode, &Self::mirrored(si), flip_z(wo))
        } else {
            Color::BLACK
        }
    }

    #[inline]
    pub fn pdf(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        if si.wi.z > 0.0 {
            self.front.pdf_local(mode, si, wo)
        } else if si.wi.z < 0.0 {
            self.back.pdf_local(mode, &Self::mirrored(si), flip_z(wo))
        } else {
            0.0
        }
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        if si.wi.z > 0.0 {
            self.front.sample_local(mode, si, u1, u2)
        } else if si.wi.z < 0.0 {
            let mut ls = self.back.sample_local(mode, &Self::mirrored(si), u1, u2)?;
            ls.wo = flip_z(ls.wo);
            Some(ls)
        } else {
            None
        }
    }
}
