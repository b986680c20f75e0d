//! Affine transforms with cached inverse, composed in Mitsuba's order.

use glam::{Mat3, Mat4, Vec3, Vec4};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub m: Mat4,
    pub inv: Mat4,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Transform = Transform { m: Mat4::IDENTITY, inv: Mat4::IDENTITY };

    /// `None` when the matrix is singular or not finite.
    pub fn from_matrix(m: Mat4) -> Option<Transform> {
        if !m.is_finite() {
            return None;
        }
        let det = m.determinant();
        if !(det.abs() > 1e-30) || !det.is_finite() {
            return None;
        }
        let inv = m.inverse();
        if !inv.is_finite() {
            return None;
        }
        Some(Transform { m, inv })
    }

    pub fn translate(v: Vec3) -> Transform {
        Transform { m: Mat4::from_translation(v), inv: Mat4::from_translation(-v) }
    }

    pub fn scale(v: Vec3) -> Option<Transform> {
        Transform::from_matrix(Mat4::from_scale(v))
    }

    /// Rotation by `angle_deg` degrees about `axis` (right-handed, as Mitsuba).
    pub fn rotate(axis: Vec3, angle_deg: f32) -> Option<Transform> {
        let len = axis.length();
        if !(len > 0.0) || !angle_deg.is_finite() {
            return None;
        }
        let r = Mat4::from_axis_angle(axis / len, angle_deg.to_radians());
        Some(Transform { m: r, inv: r.transpose() })
    }

    /// Mitsuba's `look_at`: camera space has +z forward, +y up and +x left.
    pub fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Option<Transform> {
        let dir = (target - origin).normalize();
        let left = up.cross(dir);
        if !dir.is_finite() || !(left.length() > 1e-12) {
            return None;
        }
        let left = left.normalize();
        let new_up = dir.cross(left);
        let m = Mat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0));
        Transform::from_matrix(m)
    }

    /// `self` applied after `first` (i.e. the matrix product self · first).
    pub fn after(&self, first: &Transform) -> Transform {
        Transform { m: self.m * first.m, inv: first.inv * self.inv }
    }

    pub fn inverse(&self) -> Transform {
        Transform { m: self.inv, inv: self.m }
    }

    pub fn is_identity(&self) -> bool {
        self.m == Mat4::IDENTITY
    }

    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        let r = self.m * Vec4::new(p.x, p.y, p.z, 1.0);
        if r.w == 1.0 {
            r.truncate()
        } else {
            r.truncate() / r.w
        }
    }

    #[inline]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        self.m.transform_vector3(v)
    }

    /// Normals transform by the inverse transpose (not normalised).
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        Mat3::from_mat4(self.inv).transpose() * n
    }

    /// True when the transform flips handedness (negative determinant of the linear part).
    pub fn flips_handedness(&self) -> bool {
        Mat3::from_mat4(self.m).determinant() < 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn look_at_maps_forward_to_z() {
        let t = Transform::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y).unwrap();
        let f = t.vector(Vec3::Z);
        assert!((f - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        let up = t.vector(Vec3::Y);
        assert!((up - Vec3::Y).length() < 1e-6);
        // +x is camera-left: looking down -z with +y up, left is -x... in world it is +x? check
        let left = t.vector(Vec3::X);
        assert!((left - Vec3::Y.cross(-Vec3::Z)).length() < 1e-6);
    }
    #[test]
    fn composition_order() {
        let a = Transform::translate(Vec3::X);
        let b = Transform::scale(Vec3::splat(2.0)).unwrap();
        // scale after translate: (0,0,0) -> (1,0,0) -> (2,0,0)
        let c = b.after(&a);
        assert!((c.point(Vec3::ZERO) - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-6);
        assert!((c.inverse().point(Vec3::new(2.0, 0.0, 0.0))).length() < 1e-6);
    }
}
