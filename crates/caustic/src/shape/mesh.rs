//! Triangle meshes: OBJ/PLY meshes, and `rectangle` / `cube`, which are exact as triangles.

use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{warp, Distribution1D, Frame, Transform};
use crate::texture::mesh_attribute::MeshAttribute;
use glam::{Vec2, Vec3};
use std::sync::Arc;

use super::PositionSample;

#[derive(Clone, Debug)]
pub struct TriangleMesh {
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (empty when `face_normals` or none given and none computed).
    pub normals: Vec<Vec3>,
    /// Per-vertex texture coordinates (may be empty).
    pub uvs: Vec<Vec2>,
    pub indices: Vec<[u32; 3]>,
    pub flip_normals: bool,
    area_distribution: Distribution1D,
    area: f32,
    /// Flat-shaded meshes (no vertex normals) of at most [`FACE_FRAME_LIMIT`] triangles: each
    /// triangle's [`FaceFrame`], so that a hit takes it instead of recomputing it (two square
    /// roots and a division in one dependency chain, the largest part of building the
    /// interaction). Empty otherwise.
    face_frames: Vec<FaceFrame>,
    /// Vertex and face attributes (PLY properties, for the `mesh_attribute` texture); face
    /// attributes hold one entry per triangle of `indices`.
    pub attributes: Vec<Arc<MeshAttribute>>,
}

/// Flat meshes with at most this many triangles keep their face frames (60 bytes each, at most
/// 3.9 MB a mesh): rooms, boxes and other few-polygon shapes, where a hit's frame costs as much
/// as the ray's traversal; large meshes compute it per hit.
pub const FACE_FRAME_LIMIT: usize = 1 << 16;

/// What a hit on a flat-shaded triangle needs that depends on the triangle only.
#[derive(Clone, Copy, Debug)]
struct FaceFrame {
    /// Geometric normal (after `flip_normals`).
    ng: Vec3,
    /// Shading frame: the geometric normal and the dp/du tangent.
    frame: Frame,
    dp_du: Vec3,
    dp_dv: Vec3,
}

/// Errors from [`TriangleMesh::new`]; the loader adds file and element context.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshError {
    IndexOutOfRange {
        triangle: usize,
        index: u32,
        vertex_count: usize,
    },
    NonFiniteVertex {
        vertex: usize,
    },
    AttributeCount {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    /// A named vertex or face attribute with the wrong number of values.
    NamedAttributeCount {
        name: String,
        got: usize,
        expected: usize,
    },
}

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshError::IndexOutOfRange { triangle, index, vertex_count } => write!(
                f,
                "triangle {triangle} uses vertex index {index}, but the mesh has only {vertex_count} vertices"
            ),
            MeshError::NonFiniteVertex { vertex } => write!(f, "vertex {vertex} has a NaN or infinite coordinate"),
            MeshError::AttributeCount { what, got, expected } => {
                write!(f, "mesh has {got} {what} but {expected} vertices")
            }
            MeshError::NamedAttributeCount { name, got, expected } => {
                write!(f, "attribute '{name}' has {got} values; expected {expected}")
            }
        }
    }
}

/// Result of building a mesh: the mesh and how many degenerate triangles were dropped.
pub struct MeshBuild {
    pub mesh: TriangleMesh,
    pub degenerate_dropped: usize,
    /// For each triangle kept, its index among the triangles given (for face attributes).
    pub kept: Vec<u32>,
}

impl TriangleMesh {
    /// Builds a mesh in world space. Degenerate (zero-area) triangles are dropped and counted;
    /// out-of-range indices and non-finite vertices are errors. When `normals` is empty and
    /// `face_normals` is false, smooth vertex normals are computed (area-weighted), as Mitsuba.
    #[allow(clippy::new_ret_no_self)] // returns the mesh with its build report
    pub fn new(
        positions: Vec<Vec3>,
        normals: Vec<Vec3>,
        uvs: Vec<Vec2>,
        indices: Vec<[u32; 3]>,
        to_world: &Transform,
        face_normals: bool,
        flip_normals: bool,
    ) -> Result<MeshBuild, MeshError> {
        let nv = positions.len();
        for (i, p) in positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(MeshError::NonFiniteVertex { vertex: i });
            }
        }
        if !normals.is_empty() && normals.len() != nv {
            return Err(MeshError::AttributeCount { what: "normals", got: normals.len(), expected: nv });
        }
        if !uvs.is_empty() && uvs.len() != nv {
            return Err(MeshError::AttributeCount { what: "texture coordinates", got: uvs.len(), expected: nv });
        }
        for (t, tri) in indices.iter().enumerate() {
            for &i in tri {
                if i as usize >= nv {
                    return Err(MeshError::IndexOutOfRange { triangle: t, index: i, vertex_count: nv });
                }
            }
        }
        let positions: Vec<Vec3> = positions.into_iter().map(|p| to_world.point(p)).collect();
        let mut kept = Vec::with_capacity(indices.len());
        let mut kept_index = Vec::with_capacity(indices.len());
        let mut areas = Vec::with_capacity(indices.len());
        for (i, tri) in indices.into_iter().enumerate() {
            let [a, b, c] = tri.map(|i| positions[i as usize]);
            let area = 0.5 * (b - a).cross(c - a).length();
            if area > 0.0 && area.is_finite() {
                kept.push(tri);
                kept_index.push(i as u32);
                areas.push(area);
            }
        }
        let degenerate_dropped = areas.capacity() - areas.len();
        let mut normals: Vec<Vec3> = if face_normals {
            Vec::new()
        } else if normals.is_empty() {
            let mut acc = vec![Vec3::ZERO; nv];
            for tri in &kept {
                let [a, b, c] = tri.map(|i| positions[i as usize]);
                let n = (b - a).cross(c - a); // area weighted
                for &i in tri {
                    acc[i as usize] += n;
                }
            }
            acc
        } else {
            normals.into_iter().map(|n| to_world.normal(n)).collect()
        };
        for n in normals.iter_mut() {
            let l = n.length();
            *n = if l > 0.0 && l.is_finite() { *n / l } else { Vec3::ZERO };
        }
        let area: f64 = areas.iter().map(|&a| a as f64).sum();
        let mut mesh = TriangleMesh {
            positions,
            normals,
            uvs,
            area_distribution: Distribution1D::new(&areas),
            indices: kept,
            flip_normals,
            area: area as f32,
            face_frames: Vec::new(),
            attributes: Vec::new(),
        };
        if mesh.normals.is_empty() && mesh.indices.len() <= FACE_FRAME_LIMIT {
            mesh.face_frames = (0..mesh.indices.len()).map(|prim| mesh.face_frame(prim)).collect();
        }
        Ok(MeshBuild { mesh, degenerate_dropped, kept: kept_index })
    }

    /// Adds vertex and face attributes (face attributes with one entry per triangle given to
    /// [`TriangleMesh::new`], `faces_given` of them; `kept` is its [`MeshBuild::kept`]).
    /// Wrong value counts are errors.
    pub fn with_attributes(
        mut self,
        attributes: Vec<MeshAttribute>,
        kept: &[u32],
        faces_given: usize,
    ) -> Result<TriangleMesh, MeshError> {
        for mut a in attributes {
            let dim = a.dim.max(1);
            if a.is_vertex() {
                let expected = self.positions.len() * dim;
                if a.values.len() != expected {
                    return Err(MeshError::NamedAttributeCount { name: a.name, got: a.values.len(), expected });
                }
            } else {
                let expected = faces_given * dim;
                if a.values.len() != expected {
                    return Err(MeshError::NamedAttributeCount { name: a.name, got: a.values.len(), expected });
                }
                if kept.len() * dim != a.values.len() {
                    a.values = kept.iter().flat_map(|&k| a.values[k as usize * dim..][..dim].to_vec()).collect();
                }
            }
            self.attributes.push(Arc::new(a));
        }
        Ok(self)
    }

    /// The attribute called `name`, if the mesh has it.
    pub fn attribute(&self, name: &str) -> Option<&Arc<MeshAttribute>> {
        self.attributes.iter().find(|a| a.name == name)
    }

    /// Mitsuba's `rectangle`: [-1,1]^2 in the xy-plane, facing +z.
    pub fn rectangle(to_world: &Transform, flip_normals: bool) -> TriangleMesh {
        let p = vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        // Flat: the shading normal is the geometric one (Mitsuba's +z, transformed), so no
        // per-vertex normals to interpolate and renormalise at every hit.
        let uv = vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
        let idx = vec![[0, 1, 2], [0, 2, 3]];
        Self::new(p, Vec::new(), uv, idx, to_world, true, flip_normals)
            .map(|b| b.mesh)
            .unwrap_or_else(|_| Self::empty())
    }

    /// Mitsuba's `cube`: [-1,1]^3 with outward normals, 24 vertices (flat faces).
    pub fn cube(to_world: &Transform, flip_normals: bool) -> TriangleMesh {
        let mut p = Vec::with_capacity(24);
        let mut n = Vec::with_capacity(24);
        let mut uv = Vec::with_capacity(24);
        let mut idx = Vec::with_capacity(12);
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let mut normal = Vec3::ZERO;
                normal[axis] = sign;
                let frame = Frame::from_normal(normal);
                let base = p.len() as u32;
                for (du, dv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    p.push(normal + frame.s * du + frame.t * dv);
                    n.push(normal);
                    uv.push(Vec2::new((du + 1.0) * 0.5, (dv + 1.0) * 0.5));
                }
                // s × t = n, so (0,1,2) is counter-clockwise seen from outside.
                idx.push([base, base + 1, base + 2]);
                idx.push([base, base + 2, base + 3]);
            }
        }
        Self::new(p, n, uv, idx, to_world, true, flip_normals).map(|b| b.mesh).unwrap_or_else(|_| Self::empty())
    }

    fn empty() -> TriangleMesh {
        TriangleMesh {
            positions: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
            indices: Vec::new(),
            flip_normals: false,
            area_distribution: Distribution1D::new(&[]),
            area: 0.0,
            face_frames: Vec::new(),
            attributes: Vec::new(),
        }
    }

    /// The frame of triangle `prim` of a flat-shaded mesh: the geometric normal (flipped with
    /// `flip_normals`), dp/du from the texture coordinates (the first edge without them) and the
    /// shading frame they span.
    fn face_frame(&self, prim: usize) -> FaceFrame {
        let tri = self.indices[prim];
        let [p0, p1, p2] = tri.map(|i| self.positions[i as usize]);
        let e1 = p1 - p0;
        let e2 = p2 - p0;
        let mut ng = e1.cross(e2).normalize();
        let (dp_du, dp_dv) = self.dp_duv(tri, e1, e2);
        if self.flip_normals {
            ng = -ng;
        }
        FaceFrame { ng, frame: Frame::from_normal_tangent(ng, dp_du), dp_du, dp_dv }
    }

    /// dp/du and dp/dv of a triangle with edges `e1`, `e2` from its texture coordinates
    /// (Mitsuba 3's `to_uv_basis`); the barycentric parameterisation (`e1`, `e2`) without them,
    /// or when they are degenerate (where Mitsuba's are zero).
    #[inline]
    fn dp_duv(&self, tri: [u32; 3], e1: Vec3, e2: Vec3) -> (Vec3, Vec3) {
        if self.uvs.is_empty() {
            return (e1, e2);
        }
        let [t0, t1, t2] = tri.map(|i| self.uvs[i as usize]);
        let d1 = t1 - t0;
        let d2 = t2 - t0;
        let det = d1.x * d2.y - d1.y * d2.x;
        if det.abs() > 1e-12 {
            ((e1 * d2.y - e2 * d1.y) / det, (e2 * d1.x - e1 * d2.x) / det)
        } else {
            (e1, e2)
        }
    }

    #[inline]
    pub fn triangle(&self, prim: u32) -> [Vec3; 3] {
        self.indices[prim as usize].map(|i| self.positions[i as usize])
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in &self.positions {
            b.grow(*p);
        }
        b
    }

    #[inline]
    pub fn triangle_bounds(&self, prim: u32) -> Aabb {
        let [a, b, c] = self.triangle(prim);
        let mut bb = Aabb::from_point(a);
        bb.grow(b);
        bb.grow(c);
        bb
    }

    #[inline]
    pub fn surface_area(&self) -> f32 {
        self.area
    }

    #[inline]
    pub fn intersect_triangle(&self, prim: u32, ray: &Ray) -> Option<(f32, f32, f32)> {
        let [a, b, c] = self.triangle(prim);
        intersect_triangle_watertight(ray, a, b, c)
    }

    pub fn interaction(&self, ray: &Ray, t: f32, prim: u32, b1: f32, b2: f32) -> SurfaceInteraction {
        let _ = ray;
        let tri = self.indices[prim as usize];
        let [p0, p1, p2] = tri.map(|i| self.positions[i as usize]);
        let b0 = 1.0 - b1 - b2;
        let p = p0 * b0 + p1 * b1 + p2 * b2;
        let uv = if self.uvs.is_empty() {
            Vec2::new(b1, b2)
        } else {
            let [t0, t1, t2] = tri.map(|i| self.uvs[i as usize]);
            t0 * b0 + t1 * b1 + t2 * b2
        };
        let si = |ng: Vec3, winding_flipped: bool, sh_frame: Frame, dp_du: Vec3, dp_dv: Vec3| SurfaceInteraction {
            p,
            t,
            ng,
            winding_flipped,
            sh_frame,
            uv,
            dp_du,
            dp_dv,
            wi: Vec3::Z,
            shape: 0,
            prim,
        };
        if self.normals.is_empty() {
            let f = self.face_frames.get(prim as usize).copied().unwrap_or_else(|| self.face_frame(prim as usize));
            // Flat: the shading normal is the face normal, so the winding is never flipped.
            return si(f.ng, false, f.frame, f.dp_du, f.dp_dv);
        }
        let e1 = p1 - p0;
        let e2 = p2 - p0;
        let mut ng = e1.cross(e2).normalize();
        let (dp_du, dp_dv) = self.dp_duv(tri, e1, e2);
        let [n0, n1, n2] = tri.map(|i| self.normals[i as usize]);
        let n = n0 * b0 + n1 * b1 + n2 * b2;
        let l = n.length();
        let mut ns = if l > 0.0 && l.is_finite() { n / l } else { ng };
        if self.flip_normals {
            ng = -ng;
            ns = -ns;
        }
        // pbrt-v4's FaceForward(n, ns): a mesh wound against its vertex normals shades like
        // the consistently wound one; the winding is kept in the orientation bit.
        let winding_flipped = ng.dot(ns) < 0.0;
        if winding_flipped {
            ng = -ng;
        }
        si(ng, winding_flipped, Frame::from_normal_tangent(ns, dp_du), dp_du, dp_dv)
    }

    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let (prim, _, ux) = self.area_distribution.sample_discrete(u.x);
        let b = warp::square_to_uniform_triangle(Vec2::new(ux, u.y));
        let tri = self.indices[prim];
        let [p0, p1, p2] = tri.map(|i| self.positions[i as usize]);
        let b0 = 1.0 - b.x - b.y;
        let p = p0 * b0 + p1 * b.x + p2 * b.y;
        let mut n = (p1 - p0).cross(p2 - p0).normalize();
        // The face normal on the side of the interpolated vertex normal, as a hit's `ng`
        // (pbrt-v4's Triangle::Sample; Mitsuba 3 returns the interpolated normal): an emitter
        // wound against its vertex normals emits on their side. `flip_normals` flips both.
        if !self.normals.is_empty() {
            let [n0, n1, n2] = tri.map(|i| self.normals[i as usize]);
            if (n0 * b0 + n1 * b.x + n2 * b.y).dot(n) < 0.0 {
                n = -n;
            }
        }
        if self.flip_normals {
            n = -n;
        }
        let uv = if self.uvs.is_empty() {
            b
        } else {
            let [t0, t1, t2] = tri.map(|i| self.uvs[i as usize]);
            t0 * b0 + t1 * b.x + t2 * b.y
        };
        PositionSample { p, n, uv, pdf: if self.area > 0.0 { 1.0 / self.area } else { 0.0 }, prim: prim as u32 }
    }
}

/// Watertight ray–triangle intersection (Woop, Benthin, Wald 2013). Returns (t, b1, b2) for a
/// hit with t in (0, ray.tmax). Edges shared by two triangles are never missed by both.
#[inline]
pub fn intersect_triangle_watertight(ray: &Ray, p0: Vec3, p1: Vec3, p2: Vec3) -> Option<(f32, f32, f32)> {
    // Permute so that the largest ray-direction component is z.
    let ad = ray.d.abs();
    let kz = if ad.x > ad.y {
        if ad.x > ad.z {
            0
        } else {
            2
        }
    } else if ad.y > ad.z {
        1
    } else {
        2
    };
    let mut kx = (kz + 1) % 3;
    let mut ky = (kx + 1) % 3;
    if ray.d[kz] < 0.0 {
        std::mem::swap(&mut kx, &mut ky);
    }
    let sz = 1.0 / ray.d[kz];
    let sx = ray.d[kx] * sz;
    let sy = ray.d[ky] * sz;
    let a = p0 - ray.o;
    let b = p1 - ray.o;
    let c = p2 - ray.o;
    let ax = a[kx] - sx * a[kz];
    let ay = a[ky] - sy * a[kz];
    let bx = b[kx] - sx * b[kz];
    let by = b[ky] - sy * b[kz];
    let cx = c[kx] - sx * c[kz];
    let cy = c[ky] - sy * c[kz];
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 {
        // Fall back to double precision on edges.
        let (axd, ayd, bxd, byd, cxd, cyd) = (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
        u = (cxd * byd - cyd * bxd) as f32;
        v = (axd * cyd - ayd * cxd) as f32;
        w = (bxd * ayd - byd * axd) as f32;
    }
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let az = sz * a[kz];
    let bz = sz * b[kz];
    let cz = sz * c[kz];
    let t_scaled = u * az + v * bz + w * cz;
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    if !(t > 0.0 && t < ray.tmax) {
        return None;
    }
    // barycentrics: u weights p0, v weights p1, w weights p2
    Some((t, v * inv_det, w * inv_det))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hits on flat meshes read the stored face frames; meshes too large to store them compute
    /// the same frames per hit: both give the same interaction, bit for bit (with and without
    /// texture coordinates, flipped or not). Control: a mesh with vertex normals differs.
    #[test]
    fn stored_face_frames_equal_the_per_hit_frames() {
        let mut rng = crate::math::Sampler::new(5, 0, 0, 0);
        let mut v = || Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 2.0 - 1.0;
        let positions: Vec<Vec3> = (0..30).map(|_| v()).collect();
        let uvs: Vec<Vec2> = positions.iter().map(|p| Vec2::new(p.x * 0.7 + 0.1, p.y * p.z)).collect();
        let indices: Vec<[u32; 3]> = (0..10).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        let t = Transform::rotate(Vec3::new(1.0, 2.0, 3.0), 40.0).expect("rotation");
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        let bits = |si: &SurfaceInteraction| {
            let f = &si.sh_frame;
            [si.p, si.ng, f.s, f.t, f.n, si.dp_du].map(|v| v.to_array().map(f32::to_bits))
        };
        for (tex, flip) in [(false, false), (true, false), (true, true)] {
            let uv = if tex { uvs.clone() } else { Vec::new() };
            let stored = TriangleMesh::new(positions.clone(), vec![], uv, indices.clone(), &t, true, flip)
                .expect("valid mesh")
                .mesh;
            assert_eq!(stored.face_frames.len(), stored.indices.len());
            let mut per_hit = stored.clone();
            per_hit.face_frames.clear();
            for prim in 0..stored.indices.len() as u32 {
                for (b1, b2) in [(0.2, 0.3), (0.0, 1.0), (0.45, 0.1)] {
                    let a = stored.interaction(&ray, 1.0, prim, b1, b2);
                    let b = per_hit.interaction(&ray, 1.0, prim, b1, b2);
                    assert_eq!(bits(&a), bits(&b), "triangle {prim}, uv {tex}, flip {flip}");
                    assert_eq!(a.uv.to_array().map(f32::to_bits), b.uv.to_array().map(f32::to_bits));
                }
            }
        }
        // Control: smooth normals (computed from the faces) shade differently.
        let smooth = TriangleMesh::new(positions.clone(), vec![], vec![], vec![[0, 1, 2], [0, 2, 3]], &t, false, false)
            .expect("valid mesh")
            .mesh;
        let flat = TriangleMesh::new(positions, vec![], vec![], vec![[0, 1, 2], [0, 2, 3]], &t, true, false)
            .expect("valid mesh")
            .mesh;
        assert!(smooth.face_frames.is_empty());
        let (a, b) = (smooth.interaction(&ray, 1.0, 0, 0.2, 0.3), flat.interaction(&ray, 1.0, 0, 0.2, 0.3));
        assert_ne!(bits(&a), bits(&b));
    }
    /// A smooth triangle wound against its vertex normals: a hit's `ng` is flipped to the
    /// vertex normals' side and says so (`winding_flipped`, `winding_normal` is the face
    /// normal), and sampled positions report the same side; wound with them, nothing flips.
    /// `flip_normals` flips all of it.
    #[test]
    fn mis_wound_smooth_meshes_face_ng_towards_the_vertex_normals() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let up = vec![Vec3::Z; 3];
        let ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
        for (winding, face, flip) in [
            ([0, 1, 2], Vec3::Z, false),
            ([0, 2, 1], -Vec3::Z, false),
            ([0, 2, 1], -Vec3::Z, true),
            ([0, 1, 2], Vec3::Z, true),
        ] {
            let m = TriangleMesh::new(p.clone(), up.clone(), vec![], vec![winding], &Transform::IDENTITY, false, flip)
                .expect("valid mesh")
                .mesh;
            let side = if flip { -Vec3::Z } else { Vec3::Z };
            let si = m.interaction(&ray, 1.0, 0, 0.2, 0.3);
            assert_eq!(si.ns(), side);
            assert_eq!(si.ng, side, "winding {winding:?}, flip {flip}");
            assert_eq!(si.winding_flipped, face != Vec3::Z);
            assert_eq!(si.winding_normal(), if flip { -face } else { face });
            assert_eq!(m.sample_position(Vec2::new(0.3, 0.6)).n, side);
        }
    }
    #[test]
    fn watertight_hits_and_misses() {
        let (a, b, c) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        let r = Ray::new(Vec3::new(0.25, 0.25, 1.0), Vec3::new(0.0, 0.0, -1.0));
        let (t, b1, b2) = intersect_triangle_watertight(&r, a, b, c).unwrap();
        assert!((t - 1.0).abs() < 1e-6 && (b1 - 0.25).abs() < 1e-6 && (b2 - 0.25).abs() < 1e-6);
        let r = Ray::new(Vec3::new(0.75, 0.75, 1.0), Vec3::new(0.0, 0.0, -1.0));
        assert!(intersect_triangle_watertight(&r, a, b, c).is_none());
        // Backside hit also counts.
        let r = Ray::new(Vec3::new(0.25, 0.25, -1.0), Vec3::new(0.0, 0.0, 1.0));
        assert!(intersect_triangle_watertight(&r, a, b, c).is_some());
    }
    #[test]
    fn shared_edge_is_never_missed() {
        // Two triangles sharing the diagonal of a unit square; rays exactly along the diagonal.
        let q =
            [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        for i in 0..=100 {
            let s = i as f32 / 100.0;
            let r = Ray::new(Vec3::new(s, s, 1.0), Vec3::new(0.0, 0.0, -1.0));
            let h1 = intersect_triangle_watertight(&r, q[0], q[1], q[2]);
            let h2 = intersect_triangle_watertight(&r, q[0], q[2], q[3]);
            assert!(h1.is_some() || h2.is_some(), "missed at {s}");
        }
    }
    #[test]
    fn degenerate_triangles_are_dropped_and_bad_indices_rejected() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X * 2.0];
        let b = TriangleMesh::new(
            p.clone(),
            vec![],
            vec![],
            vec![[0, 1, 2], [0, 1, 3]],
            &Transform::IDENTITY,
            false,
            false,
        )
        .unwrap();
        assert_eq!(b.degenerate_dropped, 1);
        assert_eq!(b.mesh.indices.len(), 1);
        assert!(matches!(
            TriangleMesh::new(p.clone(), vec![], vec![], vec![[0, 1, 7]], &Transform::IDENTITY, false, false),
            Err(MeshError::IndexOutOfRange { .. })
        ));
        let mut bad = p;
        bad[1].x = f32::NAN;
        assert!(matches!(
            TriangleMesh::new(bad, vec![], vec![], vec![[0, 1, 2]], &Transform::IDENTITY, false, false),
            Err(MeshError::NonFiniteVertex { vertex: 1 })
        ));
    }
    #[test]
    fn cube_has_area_24_and_outward_normals() {
        let c = TriangleMesh::cube(&Transform::IDENTITY, false);
        assert!((c.surface_area() - 24.0).abs() < 1e-4);
        for prim in 0..12 {
            let [a, b, cc] = c.triangle(prim);
            let n = (b - a).cross(cc - a);
            assert!(n.dot((a + b + cc) / 3.0) > 0.0);
        }
    }
}
