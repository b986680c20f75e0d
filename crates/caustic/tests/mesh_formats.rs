//! Mesh files written by or for Mitsuba 3 load as Mitsuba 3 loads them: `.serialized` meshes
//! (scenes/reference/meshes/make_serialized.py writes them from the documented layout; the
//! vertex and face counts are those Mitsuba 3.9.1 reports for them) and PLY attributes
//! (sphere_attribute.ply, written by Mitsuba's `Mesh.write_ply`).

use caustic::job::{load_file, Overrides};
use caustic::scene::mesh_io::read_ply;
use caustic::scene::serialized::read_serialized;
use caustic::scene::xml::LoadOptions;
use caustic::shape::Geometry;
use std::path::{Path, PathBuf};

fn meshes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/reference/meshes")
}

#[test]
fn serialized_meshes_load_as_in_mitsuba() {
    // mi.load_dict({'type': 'serialized', ...}): vertex_count, face_count, normals, texcoords.
    for (file, index, nv, nf, normals, uvs) in [
        ("shapes.serialized", 0, 66, 128, true, false),
        ("shapes.serialized", 1, 4, 2, false, true),
        ("shapes_v3.serialized", 0, 66, 128, false, false),
    ] {
        let m = read_serialized(&meshes().join(file), index).unwrap();
        assert_eq!((m.positions.len(), m.indices.len()), (nv, nf), "{file} @ {index}");
        assert_eq!((!m.normals.is_empty(), !m.uvs.is_empty()), (normals, uvs), "{file} @ {index}");
        assert_eq!(
            m.positions[1],
            glam::Vec3::new(if index == 0 { -1.0 } else { 1.0 }, if index == 0 { 0.0 } else { -1.0 }, 0.0)
        );
    }
    let e = read_serialized(&meshes().join("shapes.serialized"), 2).unwrap_err().to_string();
    assert!(e.contains("shape_index 2 is out of range: the file holds 2 meshes (0..1)"), "{e}");
    let l = load_file(&meshes().join("../serialized.xml"), &LoadOptions::default(), &Overrides::default()).unwrap();
    let tris: Vec<usize> = l
        .scene
        .shapes
        .iter()
        .filter_map(|s| match &s.geometry {
            Geometry::Mesh(m) => Some(m.indices.len()),
            _ => None,
        })
        .collect();
    assert_eq!(tris, [128, 128, 2]);
}

#[test]
fn ply_attributes_written_by_mitsuba_load() {
    let m = read_ply(&meshes().join("sphere_attribute.ply")).unwrap();
    let names: Vec<(&str, usize, usize)> =
        m.attributes.iter().map(|a| (a.name.as_str(), a.dim, a.values.len())).collect();
    // Mitsuba writes color_0..2 per vertex and color_0..2, weight_0 per face (422 vertices, 840 faces).
    assert_eq!(names, [("vertex_color", 3, 3 * 422), ("face_color", 3, 3 * 840), ("face_weight", 1, 840)]);
    let opts = LoadOptions { defaults: vec![("attr".into(), "face_weight".into())] };
    let l = load_file(&meshes().join("../mesh_attribute.xml"), &opts, &Overrides::default()).unwrap();
    let Geometry::Mesh(mesh) = &l.scene.shapes[0].geometry else { panic!() };
    assert!(mesh.attribute("face_weight").is_some_and(|a| a.values.len() == mesh.indices.len()));
}
