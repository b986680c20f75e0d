//! Error of the path tracer at equal samples per pixel under each of Mitsuba 3's samplers,
//! against the committed Mitsuba 3 references (crates/caustic/tests/reference, 32², box
//! filter), for bench/RESULTS.md ("Samplers").
//!
//! ```text
//! cargo run --release -p caustic --example sampler_error -- [SPP...] [--repeats N] [--scenes a,b]
//! ```
//! Prints, per scene and spp, each sampler's relative MSE (mean of (x − ref)² / (ref² + 10⁻²)
//! over pixels and channels, averaged over N seeds) and its ratio to `independent`'s.

use caustic::film::Filter;
use caustic::image_io::read_image;
use caustic::job::{self, render::render_scene, Overrides};
use caustic::math::{SamplerKind, SamplerSpec};
use caustic::render::RenderOptions;
use caustic::scene::xml::LoadOptions;
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut spps = Vec::new();
    let mut repeats = 8u64;
    let mut scenes = vec!["cornell_glossy".to_string(), "cornell_caustic".into(), "textured".into()];
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--repeats" => {
                repeats = args[i + 1].parse().expect("--repeats N");
                i += 1;
            }
            "--scenes" => {
                scenes = args[i + 1].split(',').map(str::to_string).collect();
                i += 1;
            }
            s => spps.push(s.parse::<u32>().expect("SPP")),
        }
        i += 1;
    }
    if spps.is_empty() {
        spps = vec![4, 16, 64];
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let kinds = [
        SamplerKind::Independent,
        SamplerKind::Stratified,
        SamplerKind::Multijitter,
        SamplerKind::Orthogonal,
        SamplerKind::LowDiscrepancy,
        SamplerKind::Sobol,
    ];
    println!("| scene | spp | {} |", kinds.map(|k| k.name()).join(" | "));
    println!("|---|---|{}", "---|".repeat(kinds.len()));
    for name in &scenes {
        let reference = read_image(&root.join(format!("crates/caustic/tests/reference/{name}.ref.exr")), true)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let opts = LoadOptions { defaults: vec![("res".into(), "32".into())] };
        let mut l = job::load_file(&root.join(format!("scenes/{name}.xml")), &opts, &Overrides::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        l.scene.filter = Filter::Box;
        for &spp in &spps {
            let mut row = Vec::new();
            for kind in kinds {
                let mut job = l.job.clone();
                job.sampler = SamplerSpec { kind, jitter: true };
                let mut rel = 0.0f64;
                for seed in 0..repeats {
                    let r = render_scene(&l.scene, &job, &RenderOptions::new(spp, 1000 + seed)).unwrap();
                    let img = r.film.image();
                    let mut e = 0.0f64;
                    for (x, y) in img.iter().zip(&reference.data) {
                        for (a, b) in x.to_array().iter().zip(y.to_array()) {
                            e += ((a - b) as f64).powi(2) / ((b as f64).powi(2) + 1e-2);
                        }
                    }
                    rel += e / (img.len() * 3) as f64 / repeats as f64;
                }
                row.push(rel);
            }
            let cells: Vec<String> = row.iter().map(|r| format!("{:.3e} ({:.2})", r, r / row[0])).collect();
            println!("| {name} | {spp} | {} |", cells.join(" | "));
        }
    }
}
