//! The job layer: one registry of estimators and one format-neutral parameter set. A
//! parameter written in a scene file, given as `-P name=value` or as a Python keyword
//! (typed values) builds the same settings with the same checks, and every error names where
//! the parameter was written.

use caustic::integrator::IntegratorSettings;
use caustic::job::{self, registry, Overrides};
use caustic::scene::params::{Origin, Param, ParamValue};
use caustic::scene::xml::LoadOptions;
use std::path::Path;

fn scene(integrator: &str) -> String {
    format!(
        r#"<scene version="3.0.0">{integrator}
           <shape type="sphere"><bsdf type="diffuse"/></shape>
           <emitter type="constant"/></scene>"#
    )
}

fn load(xml: &str, ov: &Overrides) -> Result<job::Loaded, String> {
    job::load_str(xml, "job.xml", Path::new("."), &LoadOptions::default(), ov).map_err(|e| e.to_string())
}

fn cli(integrator: Option<&str>, args: &[&str]) -> Overrides {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    Overrides::with_cli_params(integrator, &args).unwrap()
}

#[test]
fn xml_cli_and_typed_parameters_build_the_same_settings() {
    let from_xml = load(
        &scene(
            r#"<integrator type="sppm"><integer name="photons_per_pass" value="500"/>
               <float name="alpha" value="0.5"/><integer name="max_depth" value="6"/></integrator>"#,
        ),
        &Overrides::default(),
    )
    .unwrap()
    .job
    .integrator;
    let plain = scene("");
    let from_cli =
        load(&plain, &cli(Some("sppm"), &["photons_per_pass=500", "alpha=0.5", "max_depth=6"])).unwrap().job.integrator;
    let typed = Overrides {
        integrator: Some("sppm".into()),
        params: vec![
            Param::new("photons_per_pass", ParamValue::Int(500), Origin::Other("keyword 'photons_per_pass'".into())),
            Param::new("alpha", ParamValue::Float(0.5), Origin::Other("keyword 'alpha'".into())),
            Param::new("max_depth", ParamValue::Int(6), Origin::Other("keyword 'max_depth'".into())),
        ],
    };
    let from_keywords = load(&plain, &typed).unwrap().job.integrator;
    let IntegratorSettings::Progressive(p) = &from_xml else { panic!("{from_xml:?}") };
    assert_eq!((p.photons_per_pass, p.alpha, p.max_depth), (500, 0.5, 6));
    assert_eq!(from_xml, from_cli);
    assert_eq!(from_xml, from_keywords);
}

#[test]
fn errors_name_where_the_parameter_was_written() {
    let plain = scene("");
    let e = load(&plain, &cli(Some("sppm"), &["alpha=2"])).unwrap_err();
    assert!(e.contains("-P alpha=2") && e.contains("(0, 1)"), "{e}");
    let e = load(&plain, &cli(Some("sppm"), &["photon_count=5"])).unwrap_err();
    assert!(e.contains("-P photon_count=5") && e.contains("unknown parameter 'photon_count'"), "{e}");
    assert!(e.contains("photons_per_pass"), "the known names are listed: {e}");
    let e = load(&plain, &cli(Some("path"), &["max_depth=deep"])).unwrap_err();
    assert!(e.contains("-P max_depth=deep") && e.contains("an integer"), "{e}");
    let e = load(&plain, &cli(Some("nonsense"), &[])).unwrap_err();
    assert!(e.contains("--integrator nonsense") && e.contains("sppm"), "{e}");
    assert!(Overrides::with_cli_params(None, &["novalue".to_string()]).is_err());
    // In a file: file, line and element.
    let e =
        load(&scene(r#"<integrator type="sppm"><float name="alpha" value="2"/></integrator>"#), &Overrides::default())
            .unwrap_err();
    assert!(e.starts_with("job.xml:1:") && e.contains("alpha"), "{e}");
    let e = load(&scene(r#"<integrator type="pathtracer"/>"#), &Overrides::default()).unwrap_err();
    assert!(e.contains("job.xml:1:") && e.contains("unknown integrator type 'pathtracer'"), "{e}");
    let typed = Overrides {
        integrator: Some("bdpt".into()),
        params: vec![Param::new("heuristic", ParamValue::Int(3), Origin::Other("keyword 'heuristic'".into()))],
    };
    let e = load(&plain, &typed).unwrap_err();
    assert!(e.contains("keyword 'heuristic'") && e.contains("a string"), "{e}");
}

#[test]
fn overrides_keep_the_files_path_space_unless_given() {
    let xml = scene(
        r#"<integrator type="path"><integer name="max_depth" value="3"/><integer name="rr_depth" value="2"/></integrator>"#,
    );
    // Another estimator: its defaults, with the file's max_depth and rr_depth.
    let s = load(&xml, &cli(Some("bdpt"), &[])).unwrap().job.integrator;
    assert_eq!((s.name(), s.depths()), ("bdpt", (3, 2)));
    let s = load(&xml, &cli(Some("bdpt"), &["max_depth=5"])).unwrap().job.integrator;
    assert_eq!(s.depths(), (5, 2));
    // The file's own estimator: -P sets over the file's parameters.
    let s = load(&xml, &cli(None, &["rr_depth=7"])).unwrap().job.integrator;
    assert_eq!((s.name(), s.depths()), ("path", (3, 7)));
    // No <integrator>: Mitsuba's default, path.
    let s = load(&scene(""), &Overrides::default()).unwrap().job.integrator;
    assert_eq!(s, registry::defaults("path").unwrap());
}

#[test]
fn every_registered_estimator_builds_from_its_name_with_defaults() {
    let names = registry::name_list();
    assert_eq!(names.len(), registry::REGISTRY.len());
    for name in &names {
        if matches!(*name, "moment" | "aov") {
            // Wrappers: they need a nested integrator (or AOVs) to have anything to render.
            let e = registry::defaults(name).unwrap_err().to_string();
            assert!(e.contains("nested"), "{name}: {e}");
            continue;
        }
        let s = registry::defaults(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        // Aliases (ptracer, bpm, volpathmis) build the settings of the name they stand for.
        let canonical = match *name {
            "ptracer" => "lighttracer",
            "bpm" => "vcm:bpm",
            "volpathmis" => "volpath",
            n => n,
        };
        assert_eq!(s.name(), canonical);
        // The same through a file.
        let from_file = load(&scene(&format!(r#"<integrator type="{name}"/>"#)), &Overrides::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .job
            .integrator;
        assert_eq!(from_file, s, "{name}");
    }
    // vcm's mode parameter picks the member.
    let s =
        load(&scene(r#"<integrator type="vcm"><string name="mode" value="bpm"/></integrator>"#), &Overrides::default())
            .unwrap()
            .job
            .integrator;
    assert_eq!(s, registry::defaults("vcm:bpm").unwrap());
}
