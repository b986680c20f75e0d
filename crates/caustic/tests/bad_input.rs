//! The bad-input corpus `scenes/broken/`: every scene there must fail to load with an error
//! (no panic) that names the file, for XML-level problems the line and the element, and says
//! what was expected. The README's table lists each file with a substring of its message.

use caustic::job::{load_file, load_str, Overrides};
use caustic::scene::xml::LoadOptions;
use std::path::{Path, PathBuf};

fn broken_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/broken")
}

fn error_of(file: &str) -> String {
    match load_file(&broken_dir().join(file), &LoadOptions::default(), &Overrides::default()) {
        Ok(_) => panic!("{file} loaded, but it must fail"),
        Err(e) => e.to_string(),
    }
}

/// (file, "file:line: <element>" prefix or just the file name, further substrings).
const CASES: &[(&str, &str, &[&str])] = &[
    ("malformed.xml", "malformed.xml", &["malformed XML (line 4", "shepe"]),
    ("empty.xml", "empty.xml", &["malformed XML"]),
    ("missing_version.xml", "missing_version.xml:1: <scene>", &["expected <scene version=\"3.0.0\">"]),
    ("old_version.xml", "old_version.xml:1: <scene>", &["version 0.6.0", "Mitsuba 0.6-style", "snake_case"]),
    (
        "unknown_element.xml",
        "unknown_element.xml:3: <color name=\"reflectance\">",
        &["unknown element <color>", "expected an object"],
    ),
    (
        "unknown_plugin.xml",
        "unknown_plugin.xml:3: <bsdf type=\"velvet\">",
        &["unknown bsdf type 'velvet'", "supported: diffuse,"],
    ),
    (
        "unknown_integrator.xml",
        "unknown_integrator.xml:2: <integrator type=\"nonexistent\">",
        &["unknown integrator type 'nonexistent'", "supported: path"],
    ),
    (
        "unknown_parameter.xml",
        "unknown_parameter.xml:3: <float name=\"radiuss\">",
        &[
            "unknown parameter 'radiuss' of <shape type=\"sphere\">",
            "known parameters: to_world, flip_normals, center, radius",
        ],
    ),
    (
        "wrong_type.xml",
        "wrong_type.xml:3: <rgb name=\"radius\">",
        &["parameter 'radius' of <shape type=\"sphere\"> expects a float, got <rgb>"],
    ),
    (
        "bad_number.xml",
        "bad_number.xml:3: <float name=\"radius\">",
        &["expected a float, got 'abc'", "parameter 'radius' of <shape type=\"sphere\">"],
    ),
    (
        "bad_boolean.xml",
        "bad_boolean.xml:3: <boolean name=\"flip_normals\">",
        &["expected a boolean (true or false), got 'yes'"],
    ),
    (
        "negative_radius.xml",
        "negative_radius.xml:3: <float name=\"radius\">",
        &["sphere radius is -1; expected a positive value"],
    ),
    (
        "undefined_parameter.xml",
        "undefined_parameter.xml:3: <float name=\"radius\">",
        &["undefined parameter '$size'", "<default name=\"size\""],
    ),
    ("nan_transform.xml", "nan_transform.xml:4: <translate>", &["NaN or infinite", "in <transform name=\"to_world\">"]),
    ("singular_transform.xml", "singular_transform.xml:4: <scale>", &["scale (1, 0, 1) gives a singular transform"]),
    (
        "missing_spectrum_file.xml",
        "missing_spectrum_file.xml:4: <spectrum name=\"reflectance\">",
        &["cannot read spectrum file", "data.spd", "parameter 'reflectance' of <bsdf type=\"diffuse\">"],
    ),
    (
        "bad_spectrum_file.xml",
        "bad_spectrum_file.xml:4: <spectrum name=\"eta\">",
        &["bad_spectrum.spd", "wavelengths must increase (500 after 600)"],
    ),
    (
        "blackbody.xml",
        "blackbody.xml:4: <spectrum name=\"radiance\" type=\"blackbody\">",
        &["only evaluated by Mitsuba 3's spectral variants", "value=\"wavelength:value, ...\""],
    ),
    (
        "duplicate_id.xml",
        "duplicate_id.xml:3: <bsdf type=\"diffuse\" id=\"white\">",
        &["duplicate id 'white'", "duplicate_id.xml:2"],
    ),
    ("unknown_ref.xml", "unknown_ref.xml:3: <ref id=\"nowhere\">", &["unknown id 'nowhere'"]),
    (
        "reference_cycle.xml",
        "reference_cycle.xml:2: <bsdf type=\"twosided\" id=\"outer\">",
        &["reference cycle: outer -> inner -> outer"],
    ),
    (
        "include_cycle_a.xml",
        "include_cycle_b.xml:2: <include>",
        &["include cycle: include_cycle_a.xml -> include_cycle_b.xml -> include_cycle_a.xml"],
    ),
    (
        "include_cycle_b.xml",
        "include_cycle_a.xml:2: <include>",
        &["include cycle: include_cycle_b.xml -> include_cycle_a.xml -> include_cycle_b.xml"],
    ),
    ("missing_mesh.xml", "missing_mesh.xml:3: <string name=\"filename\">", &["cannot load mesh", "does_not_exist.obj"]),
    (
        "missing_texture.xml",
        "missing_texture.xml:4: <string name=\"filename\">",
        &["cannot load image", "no_such_texture.png"],
    ),
    (
        "bad_indices.xml",
        "bad_indices.xml:2: <shape type=\"ply\">",
        &["bad_indices.ply", "triangle 0 uses vertex index 7, but the mesh has only 3 vertices"],
    ),
    (
        "bad_indices_obj.xml",
        "bad_indices_obj.xml:3: <string name=\"filename\">",
        &["bad_indices.obj", "face vertex index out of bounds"],
    ),
    (
        "nan_vertex.xml",
        "nan_vertex.xml:2: <shape type=\"ply\">",
        &["nan_vertex.ply", "vertex 1 has a NaN or infinite coordinate"],
    ),
    (
        "truncated_ply.xml",
        "truncated_ply.xml:3: <string name=\"filename\">",
        &["truncated.ply", "unexpected end of file"],
    ),
    ("zero_area_light.xml", "zero_area_light.xml:4: <emitter type=\"area\">", &["zero surface area"]),
    ("zero_film.xml", "zero_film.xml:4: <integer name=\"width\">", &["film width is 0; expected at least 1"]),
    (
        "crop_outside.xml",
        "crop_outside.xml:3: <film type=\"hdrfilm\">",
        &["invalid crop window: crop_offset (20, 0) + crop size (16, 32) exceeds the film (32x32)"],
    ),
];

#[test]
fn every_broken_scene_fails_with_a_precise_message() {
    let mut failures = Vec::new();
    for (file, prefix, parts) in CASES {
        let msg = error_of(file);
        for want in std::iter::once(prefix).chain(parts.iter()) {
            if !msg.contains(want) {
                failures.push(format!("{file}: expected '{want}' in:\n    {msg}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Rows of the README table: (file, expected substring).
fn readme_rows() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(broken_dir().join("README.md")).unwrap();
    text.lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split(" | ").map(str::trim).collect();
            let unquote = |s: &str| s.trim_matches('`').to_string();
            (unquote(cells[0]), unquote(cells[cells.len() - 1]))
        })
        .collect()
}

#[test]
fn readme_lists_every_case_with_its_message() {
    let rows = readme_rows();
    let mut files: Vec<String> = std::fs::read_dir(broken_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".xml"))
        .collect();
    files.sort();
    for f in &files {
        assert!(rows.iter().any(|(r, _)| r == f), "{f} is not listed in scenes/broken/README.md");
        assert!(CASES.iter().any(|(c, _, _)| c == f), "{f} has no case in tests/bad_input.rs");
    }
    for (file, want) in &rows {
        let msg = error_of(file);
        assert!(msg.contains(want.as_str()), "{file}: README says '{want}', got:\n    {msg}");
    }
}

/// Cases that need no file: every error names the scene, no panics.
#[test]
fn inline_bad_input_never_panics() {
    let cases: &[(&str, &str)] = &[
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><float name=\"radius\" value=\"1e40\"/></shape></scene>", "finite"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><point name=\"center\" value=\"1, 2\"/></shape></scene>", "expected 3 numbers"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><float name=\"radius\" value=\"1\"/><float name=\"radius\" value=\"2\"/></shape></scene>", "given twice"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\" colour=\"red\"/></scene>", "unexpected attribute 'colour'"),
        ("<scene version=\"3.0.0\"><shape/></scene>", "needs a type attribute"),
        ("<scene version=\"3.0.0\"><film type=\"hdrfilm\"/></scene>", "must be nested inside a <sensor>"),
        ("<scene version=\"3.0.0\"><emitter type=\"area\"/></scene>", "must be nested inside a <shape>"),
        ("<scene version=\"3.0.0\"><shape type=\"instance\"><ref id=\"b\"/></shape><bsdf type=\"diffuse\" id=\"b\"/></scene>", "exactly one"),
        ("<scene version=\"3.0.0\"><shape type=\"shapegroup\" id=\"g\"><shape type=\"sphere\"><emitter type=\"area\"/></shape></shape></scene>", "emitters inside a shapegroup"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><transform name=\"to_world\"><scale x=\"1\" y=\"2\"/></transform></shape></scene>", "non-uniform"),
        ("<scene version=\"3.0.0\"><shape type=\"cube\"><transform name=\"to_world\"><rotate angle=\"30\"/></transform></shape></scene>", "axis is zero"),
        ("<scene version=\"3.0.0\"><shape type=\"cube\"><transform name=\"to_world\"><matrix value=\"1 2 3\"/></transform></shape></scene>", "16 or 9"),
        ("<scene version=\"3.0.0\"><shape type=\"cube\"><transform name=\"to_world\"><lookat origin=\"0,0,0\" target=\"0,0,0\"/></transform></shape></scene>", "coincide"),
        ("<scene version=\"3.0.0\"><shape type=\"cube\"><transform name=\"to_world\"><shear x=\"1\"/></transform></shape></scene>", "unknown transform operation <shear>"),
        ("<scene version=\"3.0.0\"><bsdf type=\"dielectric\"><string name=\"int_ior\" value=\"kryptonite\"/></bsdf></scene>", "unknown material 'kryptonite'"),
        ("<scene version=\"3.0.0\"><bsdf type=\"conductor\"><string name=\"material\" value=\"Au\"/><rgb name=\"eta\" value=\"1\"/></bsdf></scene>", "not both"),
        ("<scene version=\"3.0.0\"><bsdf type=\"roughconductor\"><float name=\"alpha_u\" value=\"0.1\"/></bsdf></scene>", "both alpha_u and alpha_v"),
        ("<scene version=\"3.0.0\"><bsdf type=\"roughconductor\"><string name=\"distribution\" value=\"phong\"/></bsdf></scene>", "unknown distribution 'phong'"),
        ("<scene version=\"3.0.0\"><bsdf type=\"twosided\"/></scene>", "one or two nested BSDFs"),
        ("<scene version=\"3.0.0\"><bsdf type=\"mask\"/></scene>", "exactly one nested BSDF"),
        ("<scene version=\"3.0.0\"><bsdf type=\"diffuse\"><spectrum name=\"reflectance\" value=\"500:1, 400:1\"/></bsdf></scene>", "wavelengths must increase"),
        ("<scene version=\"3.0.0\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"-1\"/></bsdf></scene>", "non-negative"),
        ("<scene version=\"3.0.0\"><sensor type=\"radiancemeter\"/></scene>", "unknown sensor type"),
        ("<scene version=\"3.0.0\"><shape type=\"cylinder\"><float name=\"radius\" value=\"0\"/></shape></scene>", "cylinder radius"),
        ("<scene version=\"3.0.0\"><path value=\"no/such/dir\"/></scene>", "not found"),
        ("<scene version=\"3.0.0\"><sensor type=\"perspective\"><float name=\"fov\" value=\"190\"/></sensor></scene>", "(0, 180)"),
        ("<scene version=\"3.0.0\"><sensor type=\"perspective\"><float name=\"near_clip\" value=\"0\"/></sensor></scene>", "greater than zero"),
        ("<scene version=\"3.0.0\"><sensor type=\"thinlens\"/></scene>", "aperture_radius"),
        ("<scene version=\"3.0.0\"><sensor type=\"perspective\"><transform name=\"to_world\"><scale value=\"2\"/></transform></sensor></scene>", "scale factors"),
        ("<scene version=\"3.0.0\"><sensor type=\"perspective\"><sampler type=\"independent\"><integer name=\"sample_count\" value=\"0\"/></sampler></sensor></scene>", "[1, "),
        ("<scene version=\"3.0.0\"><sensor type=\"perspective\"><film type=\"hdrfilm\"><rfilter type=\"lanczos\"/></film></sensor></scene>", "unknown rfilter type"),
        ("<scene version=\"3.0.0\"><sensor type=\"perspective\"><film type=\"hdrfilm\"><integer name=\"width\" value=\"100000\"/><integer name=\"height\" value=\"100000\"/></film></sensor></scene>", "too large"),
        ("<scene version=\"3.0.0\"><integrator type=\"path\"><integer name=\"max_depth\" value=\"-2\"/></integrator></scene>", "[-1, "),
        ("<scene version=\"3.0.0\"><integrator type=\"path\"/><integrator type=\"path\"/></scene>", "more than one <integrator>"),
        ("<scene version=\"3.0.0\"><emitter type=\"point\"><point name=\"position\" value=\"0,0,0\"/><transform name=\"to_world\"/></emitter></scene>", "not both"),
        ("<scene version=\"3.0.0\"><emitter type=\"envmap\"/></scene>", "needs a <string name=\"filename\">"),
        ("<scene version=\"3.0.0\"><emitter type=\"spot\"><float name=\"cutoff_angle\" value=\"120\"/></emitter></scene>", "cutoff_angle"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\">text</shape></scene>", "unexpected text"),
        ("<scene version=\"3.0.0\"><scene version=\"3.0.0\"/></scene>", "cannot be nested"),
        ("<scene version=\"3.0.0\"><medium type=\"homogeneous\"/></scene>", "needs an id"),
        (
            "<scene version=\"3.0.0\"><medium type=\"heterogeneous\" id=\"m\"><volume type=\"gridvolume\" name=\"sigma_t\"><string name=\"filename\" value=\"missing.vol\"/></volume></medium><shape type=\"sphere\"><ref name=\"interior\" id=\"m\"/></shape></scene>",
            "missing.vol",
        ),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><ref name=\"interior\" id=\"fog\"/></shape></scene>", "fog"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"diffuse\"/><bsdf type=\"diffuse\"/></shape></scene>", "at most one nested <bsdf>"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><texture type=\"bitmap\"><string name=\"filename\" value=\"x.png\"/></texture></shape></scene>", "unexpected nested <texture>"),
        ("<scene version=\"3.0.0\"><alias id=\"none\" as=\"x\"/></scene>", "unknown id 'none'"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"diffuse\"><texture type=\"mesh_attribute\" name=\"reflectance\"><string name=\"name\" value=\"color\"/></texture></bsdf></shape></scene>", "must start with 'vertex_' or 'face_'"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"diffuse\"><texture type=\"mesh_attribute\" name=\"reflectance\"><string name=\"name\" value=\"vertex_colour\"/></texture></bsdf></shape></scene>", "no mesh in the scene has the attribute 'vertex_colour' (no mesh has attributes)"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><emitter type=\"area\"><texture type=\"mesh_attribute\" name=\"radiance\"><string name=\"name\" value=\"face_x\"/></texture></emitter></shape></scene>", "no mesh in the scene has the attribute 'face_x'"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"diffuse\"><texture type=\"bitmap\" name=\"reflectance\"><string name=\"filename\" value=\"x.png\"/><string name=\"wrap_mode\" value=\"wrap\"/></texture></bsdf></shape></scene>", "unknown wrap_mode 'wrap' (expected 'repeat', 'mirror', 'clamp')"),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"diffuse\"><texture type=\"bitmap\" name=\"reflectance\"><string name=\"filename\" value=\"x.png\"/><string name=\"format\" value=\"half\"/></texture></bsdf></shape></scene>", "unknown format 'half'"),
        ("<scene version=\"3.0.0\"><shape type=\"serialized\"><string name=\"filename\" value=\"none.serialized\"/></shape></scene>", "none.serialized"),
        ("<scene version=\"3.0.0\"><include filename=\"nothing_here.xml\"/></scene>", "nothing_here.xml"),
        ("<bsdf type=\"diffuse\"/>", "root element must be <scene"),
        (
            "<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"principled\"><float name=\"eta\" value=\"1.4\"/><float name=\"specular\" value=\"0.5\"/></bsdf></shape></scene>",
            "either eta or specular",
        ),
        (
            "<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"principled\"><float name=\"main_specular_sampling_rate\" value=\"-1\"/></bsdf></shape></scene>",
            "main_specular_sampling_rate",
        ),
        (
            "<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"principledthin\"><float name=\"clearcoat\" value=\"1\"/></bsdf></shape></scene>",
            "clearcoat",
        ),
        (
            "<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"blendbsdf\"><float name=\"weight\" value=\"0.5\"/><bsdf type=\"diffuse\"/></bsdf></shape></scene>",
            "exactly two nested BSDFs",
        ),
        (
            "<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"blendbsdf\"><bsdf type=\"diffuse\"/><bsdf type=\"diffuse\"/></bsdf></shape></scene>",
            "needs a 'weight'",
        ),
        ("<scene version=\"3.0.0\"><shape type=\"sphere\"><bsdf type=\"null\"><float name=\"opacity\" value=\"1\"/></bsdf></shape></scene>", "opacity"),
        ("<scene version=\"three\"/>", "unsupported scene version"),
    ];
    let deep =
        format!("<scene version=\"3.0.0\">{}{}</scene>", "<bsdf type=\"twosided\">".repeat(100), "</bsdf>".repeat(100));
    let bomb = format!(
        "<scene version=\"3.0.0\"><default name=\"a0\" value=\"xxxxxxxxxxxxxxxx\"/>{}<string name=\"s\" value=\"$a24\"/></scene>",
        (1..25).map(|i| format!("<default name=\"a{i}\" value=\"$a{0}$a{0}\"/>", i - 1)).collect::<String>()
    );
    let generated = [(deep.as_str(), "nested more than 64 levels"), (bomb.as_str(), "longer than")];
    let mut failures = Vec::new();
    for (xml, want) in cases.iter().chain(generated.iter()) {
        match load_str(xml, "inline.xml", Path::new("."), &LoadOptions::default(), &Overrides::default()) {
            Ok(_) => failures.push(format!("loaded but must fail: {xml}")),
            Err(e) => {
                let msg = e.to_string();
                if !msg.contains("inline.xml") || !msg.contains(want) {
                    failures.push(format!("expected 'inline.xml' and '{want}' in:\n    {msg}\n  for {xml}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
