//! `null` surfaces are invisible to every estimator: a Cornell box with null shapes in front of
//! the camera, around the glass sphere and under the light renders bit for bit like the box
//! without them, with the path tracer, the light tracer, BDPT, VCM, the photon mapper and SPPM
//! (no vertex at a null surface, no bounce counted against max_depth, no shadow ray or
//! connection blocked; issue 14 §5). A null shape that carries an emitter stays visible as a
//! light and passes rays through.

use caustic::film::develop;
use caustic::integrator::IntegratorSettings;
use caustic::job::render::render_scene;
use caustic::job::{load_str, Overrides};
use caustic::render::RenderOptions;
use caustic::scene::xml::LoadOptions;
use std::path::Path;

const NULL_SHAPES: &str = r#"
    <shape type="rectangle"><transform name="to_world"><scale value="3"/><translate z="2"/></transform>
        <bsdf type="null"/></shape>
    <shape type="sphere"><point name="center" x="0.25" y="-0.6" z="0.1"/><float name="radius" value="0.5"/>
        <bsdf type="null"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="0.4"/><rotate x="1" angle="90"/>
        <translate x="0.25" y="0.9" z="0.1"/></transform><bsdf type="null"/></shape>
"#;

fn scenes_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn render(xml: &str, integrator: &str) -> Vec<[f32; 3]> {
    let opts = LoadOptions { defaults: vec![("res".into(), "16".into())] };
    let ov = Overrides { integrator: Some(integrator.to_string()), params: Vec::new() };
    let l = load_str(xml, "null.xml", &scenes_dir(), &opts, &ov).unwrap_or_else(|e| panic!("{e}"));
    let (scene, mut job) = (l.scene, l.job);
    job.integrator = match job.integrator {
        IntegratorSettings::PhotonMap(mut p) => {
            p.global_photons = 5_000;
            p.caustic_photons = 5_000;
            IntegratorSettings::PhotonMap(p)
        }
        IntegratorSettings::Progressive(mut p) => {
            p.photons_per_pass = 5_000;
            IntegratorSettings::Progressive(p)
        }
        other => other,
    };
    job.seed = 7;
    let r = render_scene(&scene, &job, &RenderOptions::new(4, 7)).unwrap_or_else(|e| panic!("{integrator}: {e}"));
    develop(&r.film.data).iter().map(|c| [c.r, c.g, c.b]).collect()
}

#[test]
fn null_surfaces_change_no_estimator_image() {
    let base = std::fs::read_to_string(scenes_dir().join("cornell_caustic.xml")).unwrap();
    let with_null = base.replacen("</scene>", &format!("{NULL_SHAPES}</scene>"), 1);
    assert_ne!(base, with_null);
    for integrator in ["path", "lighttracer", "bdpt", "vcm", "photonmapper", "sppm"] {
        let a = render(&base, integrator);
        let b = render(&with_null, integrator);
        assert!(a.iter().flatten().any(|&v| v > 0.0), "{integrator}: black image");
        assert!(a == b, "{integrator}: a null surface changed the image");
    }
}

#[test]
fn null_shape_with_an_emitter_is_a_light_rays_pass_through() {
    let xml = r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="3"/></integrator>
        <sensor type="perspective"><float name="fov" value="30"/>
            <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
            <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/>
                <rfilter type="box"/></film></sensor>
        <shape type="rectangle"><transform name="to_world"><scale value="5"/></transform>
            <bsdf type="null"/><emitter type="area"><rgb name="radiance" value="2"/></emitter></shape>
        <shape type="rectangle"><transform name="to_world"><scale value="5"/><translate z="-1"/></transform>
            <emitter type="area"><rgb name="radiance" value="3"/></emitter></shape>
    </scene>"#;
    let l = load_str(xml, "null_light.xml", Path::new("."), &LoadOptions::default(), &Overrides::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let r = render_scene(&l.scene, &l.job, &RenderOptions::new(4, 1)).unwrap();
    // The camera sees the null light (2) and, through it, the light behind (3).
    for c in &develop(&r.film.data) {
        assert!((c.r - 5.0).abs() < 1e-3 && (c.b - 5.0).abs() < 1e-3, "{c:?}");
    }
}
