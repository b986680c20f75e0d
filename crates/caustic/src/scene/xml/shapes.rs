//! `<shape>` elements of the XML builder: shapes, shape groups and instances, area emitters.

use super::build::Builder;
use super::tree::{Kind, Params};
use crate::light::{AreaLight, Light};
use crate::math::{Mat3, SpectrumRole, Transform};
use crate::scene::mesh_io::{read_obj, read_ply, MeshData};
use crate::scene::serialized::read_serialized;
use crate::scene::SceneError;
use crate::shape::{Cylinder, Disk, Geometry, Shape, Sphere, TriangleMesh};
use crate::texture::Texture;
use glam::Vec3;
use std::sync::Arc;

/// Geometry of a shape before it is placed in the world.
#[derive(Clone, Debug)]
pub(super) enum Geom {
    Mesh { data: Arc<MeshData>, face_normals: bool },
    Rectangle,
    Cube,
    Disk,
    Sphere { center: Vec3, radius: f32 },
    Cylinder { p0: Vec3, p1: Vec3, radius: f32 },
}

/// A shape with its object-to-world transform; instances copy templates with a composed
/// transform.
#[derive(Clone, Debug)]
pub(super) struct Template {
    pub(super) geom: Geom,
    pub(super) to_world: Transform,
    pub(super) flip_normals: bool,
    pub(super) bsdf: u32,
    /// Area emitter radiance and the `<emitter>` object (for messages).
    pub(super) emitter: Option<(Texture, usize)>,
    pub(super) name: String,
    pub(super) object: usize,
    /// `Scene::media` indices of the `interior` and `exterior` media.
    pub(super) interior: Option<u32>,
    pub(super) exterior: Option<u32>,
}

impl<'t> Builder<'t> {
    pub(super) fn top_level_shape(&mut self, o: usize) -> Result<(), SceneError> {
        let obj = &self.tree.objects[o];
        if obj.ty == "shapegroup" {
            self.shapegroup(o)?;
            return Ok(());
        }
        if obj.ty == "instance" {
            return self.instance(o);
        }
        let mut out = Vec::new();
        self.shape_templates(o, &mut out)?;
        for t in out {
            self.instantiate(t)?;
        }
        Ok(())
    }

    /// The templates of a shapegroup (built once, shared by its instances).
    pub(super) fn shapegroup(&mut self, o: usize) -> Result<Arc<Vec<Template>>, SceneError> {
        if let Some(g) = self.groups.get(&o) {
            return Ok(g.clone());
        }
        self.enter(o)?;
        let p = Params::new(self.tree, o);
        let mut out = Vec::new();
        for (child, prop) in p.nested(Kind::Shape) {
            let c = &self.tree.objects[child];
            if c.ty == "shapegroup" {
                return Err(prop.loc.error("a <shape type=\"shapegroup\"> cannot contain another shapegroup"));
            }
            self.shape_templates(child, &mut out)?;
        }
        for t in &out {
            if let Some((_, e)) = &t.emitter {
                return Err(self.tree.objects[*e]
                    .loc
                    .error("emitters inside a shapegroup are not supported (instancing of emitters)"));
            }
        }
        p.finish()?;
        self.leave();
        let g = Arc::new(out);
        self.groups.insert(o, g.clone());
        Ok(g)
    }

    /// An `<shape type="instance">`: its group's shapes are built once, in group space (the
    /// first instance builds them), and the instance is a transform of them in the two-level
    /// BVH ([`crate::accel::instance`]), so instances share the group's geometry in memory.
    fn instance(&mut self, o: usize) -> Result<(), SceneError> {
        let tree = self.tree;
        let obj = &tree.objects[o];
        let p = Params::new(tree, o);
        let to_world = p.transform("to_world")?;
        let groups: Vec<_> = p.nested(Kind::Shape);
        let [(g, gprop)] = groups.as_slice() else {
            return Err(obj.loc.error("<shape type=\"instance\"> needs exactly one <ref id=\"...\"/> to a shapegroup"));
        };
        if tree.objects[*g].ty != "shapegroup" {
            return Err(gprop.loc.error(format!(
                "an instance must refer to a <shape type=\"shapegroup\">, not <{}>",
                tree.objects[*g].loc.element
            )));
        }
        p.finish()?;
        let group = match self.group_index.get(g) {
            Some(&i) => i,
            None => {
                let templates = self.shapegroup(*g)?;
                let first = self.shapes.len() as u32;
                for t in templates.iter() {
                    self.instantiate(t.clone())?;
                }
                let i = self.instancing.groups.len() as u32;
                self.instancing.groups.push(first..self.shapes.len() as u32);
                self.group_index.insert(*g, i);
                i
            }
        };
        self.instancing.instances.push((group, to_world));
        Ok(())
    }

    /// Builds the templates of one `<shape>` (one, or a group's copies for an `instance`).
    pub(super) fn shape_templates(&mut self, o: usize, out: &mut Vec<Template>) -> Result<(), SceneError> {
        let tree = self.tree;
        let obj = &tree.objects[o];
        let p = Params::new(tree, o);
        let name = obj.id.clone().unwrap_or_else(|| format!("{} (line {})", obj.ty, obj.loc.line));
        if obj.ty == "instance" {
            return Err(obj.loc.error("an instance cannot be inside a shapegroup (groups do not nest)"));
        }
        let to_world = p.transform("to_world")?;
        let flip_normals = p.bool("flip_normals", false)?;
        let geom = match obj.ty.as_str() {
            "obj" | "ply" | "serialized" => {
                let (file, floc) = p.string_required("filename")?;
                let face_normals = p.bool("face_normals", false)?;
                let path = floc.resolve(file, &self.search_dirs());
                self.note_file(&path);
                let data = if obj.ty == "obj" {
                    let flip_tex = p.bool("flip_tex_coords", true)?;
                    read_obj(&path, flip_tex)
                } else if obj.ty == "serialized" {
                    let index = p.int_in("shape_index", 0, 0, u32::MAX as i64)?;
                    read_serialized(&path, index as usize)
                } else {
                    read_ply(&path)
                }
                .map_err(|e| floc.error(format!("cannot load mesh: {e}")))?;
                if data.skipped_faces > 0 {
                    self.warn(&obj.loc, format!("{}: skipped {} faces with fewer than 3 vertices", path.display(), data.skipped_faces));
                }
                Geom::Mesh { data: Arc::new(data), face_normals }
            }
            "rectangle" => Geom::Rectangle,
            "cube" => Geom::Cube,
            "disk" => Geom::Disk,
            "cylinder" => {
                let p0 = p.vec3_opt("p0")?.unwrap_or(Vec3::ZERO);
                let p1 = p.vec3_opt("p1")?.unwrap_or(Vec3::Z);
                let radius = p.float("radius", 1.0)?;
                if !(radius > 0.0) {
                    let l = p.get("radius").map(|q| &q.loc).unwrap_or(&obj.loc);
                    return Err(l.error(format!("cylinder radius is {radius}; expected a positive value")));
                }
                if p0 == p1 {
                    return Err(obj.loc.error("cylinder p0 and p1 are the same point (a cylinder of length 0)"));
                }
                Geom::Cylinder { p0, p1, radius }
            }
            "sphere" => {
                let center = p.vec3_opt("center")?.unwrap_or(Vec3::ZERO);
                let radius = p.float("radius", 1.0)?;
                if !(radius > 0.0) {
                    let l = p.get("radius").map(|q| &q.loc).unwrap_or(&obj.loc);
                    return Err(l.error(format!("sphere radius is {radius}; expected a positive value")));
                }
                Geom::Sphere { center, radius }
            }
            "shapegroup" => return Err(obj.loc.error("a shapegroup can only appear at the top level of the scene")),
            other => {
                return Err(obj.loc.error(format!(
                    "unknown shape type '{other}' (supported: obj, ply, serialized, rectangle, disk, sphere, cylinder, cube, shapegroup, instance)"
                )))
            }
        };
        let emitter = match p.nested_one(Kind::Emitter)? {
            Some((e, prop)) => {
                // As in Mitsuba 3, an emitter belongs to one shape (a <ref> to an area emitter
                // another shape already has is an error, not a copy).
                if let Some(&first) = self.emitter_owner.get(&e) {
                    if first != o {
                        let f = &self.tree.objects[first].loc;
                        return Err(prop.loc.error(format!(
                            "this area emitter is already attached to <{}> (line {}); an emitter belongs to one shape, as in Mitsuba 3",
                            f.element, f.line
                        )));
                    }
                }
                self.emitter_owner.insert(e, o);
                Some((self.area_emitter(e)?, e))
            }
            None => None,
        };
        let bsdf = match p.nested_one(Kind::Bsdf)? {
            Some((b, _)) => self.bsdf_index(b)?,
            // Mitsuba 3: a shape without a BSDF is diffuse 0.5, except an emitter, which is black.
            None if emitter.is_some() => self.black_bsdf(),
            None => self.default_bsdf(),
        };
        let (interior, exterior) = self.shape_media(&p)?;
        p.finish()?;
        out.push(Template { geom, to_world, flip_normals, bsdf, emitter, name, object: o, interior, exterior });
        Ok(())
    }

    pub(super) fn area_emitter(&mut self, e: usize) -> Result<Texture, SceneError> {
        let obj = &self.tree.objects[e];
        if obj.ty != "area" {
            return Err(obj.loc.error(format!(
                "only <emitter type=\"area\"> can be nested in a shape, not '{}'; move it to the top level",
                obj.ty
            )));
        }
        let p = Params::new(self.tree, e);
        let radiance = self.texture_param_as(&p, "radiance", 1.0, SpectrumRole::Emission)?;
        self.sampling_weight(&p)?;
        p.finish()?;
        Ok(radiance)
    }

    pub(super) fn instantiate(&mut self, t: Template) -> Result<(), SceneError> {
        let obj = &self.tree.objects[t.object];
        let geometry = match t.geom {
            Geom::Mesh { data, face_normals } => {
                let data = Arc::try_unwrap(data).unwrap_or_else(|a| (*a).clone());
                let faces_given = data.indices.len();
                let build = TriangleMesh::new(
                    data.positions,
                    data.normals,
                    data.uvs,
                    data.indices,
                    &t.to_world,
                    face_normals,
                    t.flip_normals,
                )
                .map_err(|e| {
                    let file = Params::new(self.tree, t.object)
                        .string_opt("filename")
                        .ok()
                        .flatten()
                        .map(|(f, _)| f.to_string())
                        .unwrap_or_default();
                    obj.loc.error(format!("invalid mesh '{file}': {e}"))
                })?;
                if build.degenerate_dropped > 0 && self.degenerate_warned.insert(t.object) {
                    self.warn(
                        &obj.loc,
                        format!("dropped {} degenerate (zero-area) triangles", build.degenerate_dropped),
                    );
                }
                let mesh = build
                    .mesh
                    .with_attributes(data.attributes, &build.kept, faces_given)
                    .map_err(|e| obj.loc.error(format!("invalid mesh: {e}")))?;
                Geometry::Mesh(mesh)
            }
            Geom::Rectangle => Geometry::Mesh(TriangleMesh::rectangle(&t.to_world, t.flip_normals)),
            Geom::Cube => Geometry::Mesh(TriangleMesh::cube(&t.to_world, t.flip_normals)),
            Geom::Disk => Geometry::Disk(Disk::new(t.to_world, t.flip_normals)),
            Geom::Cylinder { p0, p1, radius } => Geometry::Cylinder(
                Cylinder::new(&t.to_world, p0, p1, radius, t.flip_normals)
                    .ok_or_else(|| obj.loc.error("the cylinder's to_world is singular"))?,
            ),
            Geom::Sphere { center, radius } => {
                let m = t.to_world.after(&Transform::translate(center));
                let l = Mat3::from_mat4(m.m);
                let (c0, c1, c2) = (l.x_axis, l.y_axis, l.z_axis);
                let s = c0.length();
                let tol = 1e-4 * s.max(1e-30);
                let similar = (c1.length() - s).abs() <= tol
                    && (c2.length() - s).abs() <= tol
                    && c0.dot(c1).abs() <= tol * s
                    && c0.dot(c2).abs() <= tol * s
                    && c1.dot(c2).abs() <= tol * s;
                if !similar {
                    return Err(obj.loc.error(
                        "a sphere's to_world may only rotate, scale uniformly and translate (non-uniform scales and shears are not permitted)",
                    ));
                }
                let r = Mat3::from_cols(c0 / s, c1 / s, c2 / s);
                let rotation = (!r.abs_diff_eq(Mat3::IDENTITY, 1e-6)).then_some(r);
                // A mirroring to_world turns the sphere inside out: Mitsuba 3 flips its normals
                // (its decomposition's scale comes out negative).
                let flip = t.flip_normals ^ (l.determinant() < 0.0);
                Geometry::Sphere(Sphere { rotation, ..Sphere::new(m.point(Vec3::ZERO), radius * s, flip) })
            }
        };
        let index = self.shapes.len() as u32;
        let mut shape = Shape::new(geometry, t.bsdf, t.name);
        shape.interior = t.interior;
        shape.exterior = t.exterior;
        if let Some((radiance, e)) = t.emitter {
            let area = shape.surface_area();
            if !(area > 0.0) || !area.is_finite() {
                return Err(self.tree.objects[e].loc.error(format!(
                    "the emitting shape '{}' has zero surface area (area light with no area)",
                    shape.name
                )));
            }
            shape.light = Some(self.lights.len() as u32);
            self.lights.push(Light::Area(AreaLight { shape: index, radiance }));
        }
        self.shapes.push(shape);
        Ok(())
    }

    // -----------------------------------------------------------------------------------------
    // Textures
    // -----------------------------------------------------------------------------------------
}
