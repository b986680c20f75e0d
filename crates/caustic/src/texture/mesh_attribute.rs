//! Mitsuba 3's `mesh_attribute` texture: a per-vertex or per-face attribute of the mesh that
//! was hit, as a texture.
//!
//! | parameter | type   | default    | meaning                                                  |
//! |-----------|--------|------------|----------------------------------------------------------|
//! | `name`    | string | (required) | attribute name, starting with `vertex_` or `face_`       |
//! | `scale`   | float  | 1          | factor applied to the attribute value                    |
//!
//! Vertex attributes are interpolated with the hit's barycentric coordinates, face attributes
//! are constant over each triangle. Attributes come from PLY files (see `scene/mesh_io.rs` for
//! how properties are grouped and named, as Mitsuba's `ply` plugin does: `vertex_color`,
//! `face_weight`, …); they have 1 or 3 components. A 1-component attribute is grey; the scalar
//! lookup (`eval_1`) of a 3-component attribute is its luminance (Mitsuba 3 refuses that in its
//! scalar variants and returns 0 in its JIT variants).
//!
//! The texture is shared by every shape whose BSDF uses it; after the scene's shapes are
//! built, the loader gives it each shape's attribute of that name ([`MeshAttributeTexture::bind`]).
//! A shape without the attribute evaluates to 0, as in Mitsuba 3's JIT variants; the loader
//! rejects a texture whose attribute no shape of the scene has. Lookups that carry no hit
//! (uv only) evaluate to 0; an area emitter's radiance is looked up at the hit, and at the
//! triangle of each position sampled on it (`PositionSample::tex_point`) for next-event
//! estimation and emission. Mitsuba 3.9 builds the surface interaction of a sampled emitter
//! point with `prim_index` 0 (`SurfaceInteraction(const PositionSample3f&)`), so its
//! next-event estimate of a mesh_attribute emitter reads triangle 0's attribute; caustic reads
//! the sampled triangle's, which agrees with what BSDF sampling finds.

use crate::math::Color;
use glam::{Vec2, Vec3};
use std::sync::{Arc, OnceLock};

/// Where on the attribute's mesh a lookup is: the shape index, the triangle, and the hit point.
#[derive(Clone, Copy, Debug)]
pub struct MeshPoint {
    pub shape: u32,
    pub prim: u32,
    pub p: Vec3,
}

/// One named attribute of one mesh, as the mesh's triangles use it (after degenerate triangles
/// were dropped).
#[derive(Clone, Debug)]
pub struct MeshAttribute {
    /// `vertex_…` or `face_…`.
    pub name: String,
    /// 1 or 3.
    pub dim: usize,
    /// Per-vertex or per-face values, `dim` per entry.
    pub values: Vec<f32>,
}

impl MeshAttribute {
    pub fn is_vertex(&self) -> bool {
        self.name.starts_with("vertex_")
    }

    #[inline]
    fn value(&self, i: usize) -> Color {
        if self.dim == 1 {
            Color::splat(self.values[i])
        } else {
            Color::new(self.values[3 * i], self.values[3 * i + 1], self.values[3 * i + 2])
        }
    }
}

/// What a bound attribute needs to evaluate on its mesh: the attribute and, for vertex
/// attributes, each triangle's vertex indices and positions (world space) to recover the
/// barycentric coordinates of a hit point.
#[derive(Clone, Debug)]
pub struct BoundAttribute {
    pub attribute: Arc<MeshAttribute>,
    pub indices: Arc<Vec<[u32; 3]>>,
    pub positions: Arc<Vec<Vec3>>,
}

impl BoundAttribute {
    #[inline]
    fn eval(&self, prim: u32, p: Vec3) -> Color {
        let Some(tri) = self.indices.get(prim as usize) else { return Color::BLACK };
        if !self.attribute.is_vertex() {
            return self.attribute.value(prim as usize);
        }
        let [a, b, c] = tri.map(|i| self.positions[i as usize]);
        let (e1, e2, d) = (b - a, c - a, p - a);
        let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let (dp1, dp2) = (d.dot(e1), d.dot(e2));
        let det = d11 * d22 - d12 * d12;
        if !(det > 0.0) {
            return self.attribute.value(tri[0] as usize);
        }
        let b1 = ((d22 * dp1 - d12 * dp2) / det).clamp(0.0, 1.0);
        let b2 = ((d11 * dp2 - d12 * dp1) / det).clamp(0.0, 1.0 - b1);
        let [v0, v1, v2] = tri.map(|i| self.attribute.value(i as usize));
        v0 * (1.0 - b1 - b2) + v1 * b1 + v2 * b2
    }
}

#[derive(Debug)]
pub struct MeshAttributeTexture {
    pub name: String,
    pub scale: f32,
    /// Per shape index: that shape's attribute `name`, if it has one. Set once by the loader.
    per_shape: OnceLock<Vec<Option<BoundAttribute>>>,
}

impl MeshAttributeTexture {
    pub fn new(name: String, scale: f32) -> MeshAttributeTexture {
        MeshAttributeTexture { name, scale, per_shape: OnceLock::new() }
    }

    /// Gives the texture each shape's attribute (indexed like `Scene::shapes`). Later calls
    /// are ignored.
    pub fn bind(&self, per_shape: Vec<Option<BoundAttribute>>) {
        let _ = self.per_shape.set(per_shape);
    }

    #[inline]
    pub fn eval(&self, at: Option<MeshPoint>) -> Color {
        let Some(at) = at else { return Color::BLACK };
        match self.per_shape.get().and_then(|v| v.get(at.shape as usize)) {
            Some(Some(b)) => b.eval(at.prim, at.p) * self.scale,
            _ => Color::BLACK,
        }
    }

    #[inline]
    pub fn eval_1(&self, at: Option<MeshPoint>) -> f32 {
        self.eval(at).luminance()
    }

    fn values(&self) -> impl Iterator<Item = Color> + '_ {
        self.per_shape.get().into_iter().flatten().flatten().flat_map(|b| {
            let a = &b.attribute;
            (0..a.values.len() / a.dim.max(1)).map(move |i| a.value(i))
        })
    }

    /// Largest value over the bound attributes (`scale` before binding: attributes are
    /// expected in [0, 1]).
    pub fn max_value(&self) -> f32 {
        if self.per_shape.get().is_none() {
            return self.scale.max(0.0);
        }
        self.values().map(|c| c.max_component()).fold(0.0f32, f32::max) * self.scale
    }

    /// Mean over the bound attributes' entries (`scale / 2` before binding).
    pub fn mean(&self) -> Color {
        let (mut sum, mut n) = (Color::BLACK, 0usize);
        for c in self.values() {
            sum += c;
            n += 1;
        }
        if n == 0 {
            return Color::splat(0.5 * self.scale);
        }
        sum / n as f32 * self.scale
    }
}

/// A texture lookup: the uv coordinates and, where the lookup is at a surface hit, where on
/// which mesh (for [`MeshAttributeTexture`]). `Vec2` converts into a lookup with no hit.
#[derive(Clone, Copy, Debug)]
pub struct TexPoint {
    pub uv: Vec2,
    pub mesh: Option<MeshPoint>,
}

impl From<Vec2> for TexPoint {
    #[inline]
    fn from(uv: Vec2) -> TexPoint {
        TexPoint { uv, mesh: None }
    }
}

impl From<&crate::geometry::SurfaceInteraction> for TexPoint {
    #[inline]
    fn from(si: &crate::geometry::SurfaceInteraction) -> TexPoint {
        TexPoint { uv: si.uv, mesh: Some(MeshPoint { shape: si.shape, prim: si.prim, p: si.p }) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_attributes_interpolate_and_face_attributes_are_constant() {
        let positions = Arc::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y]);
        let indices = Arc::new(vec![[0, 1, 2]]);
        let vertex =
            MeshAttribute { name: "vertex_color".into(), dim: 3, values: vec![1., 0., 0., 0., 1., 0., 0., 0., 1.] };
        let face = MeshAttribute { name: "face_weight".into(), dim: 1, values: vec![0.25] };
        let bind = |a: MeshAttribute| {
            let t = MeshAttributeTexture::new(a.name.clone(), 2.0);
            t.bind(vec![
                None,
                Some(BoundAttribute { attribute: Arc::new(a), indices: indices.clone(), positions: positions.clone() }),
            ]);
            t
        };
        let (v, f) = (bind(vertex), bind(face));
        let at = |shape, p: Vec3| Some(MeshPoint { shape, prim: 0, p });
        let c = v.eval(at(1, Vec3::new(0.25, 0.5, 0.0)));
        assert!((c.r - 0.5).abs() < 1e-6 && (c.g - 0.5).abs() < 1e-6 && (c.b - 1.0).abs() < 1e-6, "{c:?}");
        assert_eq!(f.eval(at(1, Vec3::new(0.1, 0.1, 0.0))), Color::splat(0.5));
        // A shape without the attribute, a lookup without a hit, a bad triangle index: 0.
        assert!(f.eval(at(0, Vec3::ZERO)).is_black());
        assert!(f.eval(None).is_black());
        assert!(f.eval(Some(MeshPoint { shape: 1, prim: 7, p: Vec3::ZERO })).is_black());
        assert_eq!(f.max_value(), 0.5);
        assert_eq!(v.mean(), Color::splat(2.0 / 3.0));
    }
}
