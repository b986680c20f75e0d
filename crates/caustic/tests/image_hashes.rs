//! The guard of issue 15's pure moves: short renders of every integrator on every shipped
//! scene at fixed seeds, each image hashed (FNV-1a over the f32 bits of the developed film).
//! A commit that only moves code keeps every hash; a commit that changes what is computed
//! (a merged NEE routine, a fixed bias) changes some and must say so, pass the statistical
//! tests, and re-bless the list:
//!
//! ```sh
//! CAUSTIC_BLESS_HASHES=1 cargo test --release -p caustic --test image_hashes
//! ```
//!
//! which rewrites `tests/reference/image_hashes.txt`. Renders are 24² with a few samples,
//! passes or iterations and small photon maps: about a second each in release. Scenes that
//! need generated data (`mesh_bumpy.xml`: `bench/gen_bumpy_sphere.py`) are left out when the
//! data is missing. Images are identical for any thread count, so the hashes do not depend on
//! the machine's cores; they do depend on the build target's floating-point code (x86-64-v2,
//! `.cargo/config.toml`).

use caustic::film::develop;
use caustic::integrator::IntegratorSettings;
use caustic::job::render::render_scene;
use caustic::job::{load_file, Overrides};
use caustic::progressive::checkpoint::fnv1a64;
use caustic::render::RenderOptions;
use caustic::scene::xml::LoadOptions;
use std::path::{Path, PathBuf};

const SEED: u64 = 0x15AA_5EED;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped_scenes() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for dir in ["scenes", "scenes/vcm"] {
        for e in std::fs::read_dir(repo().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "xml") {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

/// The hash of `integrator`'s short render of `scene`, or why it was not rendered.
fn render_hash(scene: &Path, integrator: &str) -> Result<u64, String> {
    let opts = LoadOptions { defaults: vec![("res".into(), "24".into())] };
    let ov = Overrides { integrator: Some(integrator.to_string()), params: Vec::new() };
    let l = load_file(scene, &opts, &ov).map_err(|e| format!("not loaded: {e}"))?;
    let (s, mut job) = (l.scene, l.job);
    job.integrator = match job.integrator {
        IntegratorSettings::PhotonMap(mut p) => {
            p.global_photons = 20_000;
            p.caustic_photons = 20_000;
            IntegratorSettings::PhotonMap(p)
        }
        IntegratorSettings::Progressive(mut p) => {
            p.photons_per_pass = 10_000;
            IntegratorSettings::Progressive(p)
        }
        IntegratorSettings::Ppb(mut p) => {
            p.photons_per_pass = 2_000;
            IntegratorSettings::Ppb(p)
        }
        other => other,
    };
    job.seed = SEED;
    let spp = match &job.integrator {
        IntegratorSettings::Path(_) => 8,
        _ => 2,
    };
    let r = render_scene(&s, &job, &RenderOptions::new(spp, SEED)).map_err(|e| format!("refused: {e}"))?;
    let mut bytes = Vec::with_capacity(r.film.data.len() * 12);
    for c in develop(&r.film.data) {
        for v in [c.r, c.g, c.b] {
            bytes.extend_from_slice(&v.to_bits().to_le_bytes());
        }
    }
    Ok(fnv1a64(&bytes))
}

#[test]
fn every_integrator_on_every_shipped_scene_renders_the_blessed_image() {
    let list = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/image_hashes.txt");
    let mut lines = Vec::new();
    for scene in shipped_scenes() {
        let rel = scene.strip_prefix(repo()).unwrap_or(&scene).to_string_lossy().replace('\\', "/");
        for name in caustic::job::registry::name_list() {
            if matches!(name, "moment" | "aov") {
                // Wrappers: their image is a nested integrator's (tests/integrator_wrappers.rs).
                continue;
            }
            let value = match render_hash(&scene, name) {
                Ok(h) => format!("{h:016x}"),
                Err(e) if e.starts_with("not loaded") => {
                    eprintln!("{rel}: left out, {e}");
                    break;
                }
                // A refusal is part of the behaviour too (e.g. an emitter kind an estimator
                // does not take yet): its first words are kept.
                Err(e) => format!("refused:{}", e.split_whitespace().take(6).collect::<Vec<_>>().join("_")),
            };
            lines.push(format!("{rel} {name} {value}"));
        }
    }
    let text = lines.join("\n") + "\n";
    if std::env::var_os("CAUSTIC_BLESS_HASHES").is_some() {
        std::fs::write(&list, &text).unwrap();
        eprintln!("blessed {} hashes into {}", lines.len(), list.display());
        return;
    }
    let blessed = std::fs::read_to_string(&list).unwrap_or_default();
    let blessed: std::collections::BTreeMap<(&str, &str), &str> = blessed
        .lines()
        .filter_map(|l| {
            let mut it = l.split(' ');
            Some(((it.next()?, it.next()?), it.next()?))
        })
        .collect();
    let mut changed = Vec::new();
    for l in &lines {
        let mut it = l.split(' ');
        let (scene, name, value) = (it.next().unwrap(), it.next().unwrap(), it.next().unwrap());
        match blessed.get(&(scene, name)) {
            Some(&b) if b == value => {}
            Some(&b) => changed.push(format!("{scene} {name}: {b} -> {value}")),
            None => changed.push(format!("{scene} {name}: not blessed ({value})")),
        }
    }
    assert!(
        changed.is_empty(),
        "{} of {} images differ from tests/reference/image_hashes.txt (re-bless with \
         CAUSTIC_BLESS_HASHES=1 when the change is meant to change them):\n  {}",
        changed.len(),
        lines.len(),
        changed.join("\n  ")
    );
}
