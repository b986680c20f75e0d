//! Photon splatting against gathering (issue 18, `estimate = splat|gather` of the progressive
//! family) on the same photons and the same visible points, in the same run: one sppm pass's
//! photons and camera visible points are traced once
//! ([`ProgressiveRenderer::prepare_estimate`]), then each group times the whole photon estimate
//! as a pass runs it — gather: build the grid over the photons, query it at every visible
//! point; splat: build the grid over the visible points (each in every cell its disc
//! overlaps), look up every photon's cell, reduce the records in photon order. Both count the
//! same photons at every point (checked before timing).
//!
//! Cases: the Cornell box with a glass caustic at 256² with one global radius (the automatic
//! one, 5 · scene radius / 256) and with footprint radii (`footprint_scale = 1`, radii that vary
//! over the image), and the glass ball focusing a small light, with footprint radii.
//! `RAYON_NUM_THREADS=2 cargo bench -p caustic --bench photon_splat`.

use caustic::job::{load_file, Overrides};
use caustic::progressive::{PhotonEstimate, ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings};
use caustic::scene::xml::LoadOptions;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

const PHOTONS: usize = 200_000;

fn estimates(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for (name, footprint_scale) in [("cornell_caustic", 0.0f32), ("cornell_caustic", 1.0), ("glass_ball_focus", 1.0)] {
        let opts = LoadOptions { defaults: vec![("res".into(), "256".into())] };
        let loaded = load_file(&root.join(format!("{name}.xml")), &opts, &Overrides::default()).expect("scene");
        let settings = ProgressiveSettings {
            photons_per_pass: PHOTONS,
            footprint_scale,
            ..ProgressiveSettings::new(ProgressiveMethod::Sppm)
        };
        let mut r = ProgressiveRenderer::new(&loaded.scene, settings, 7);
        r.prepare_estimate();
        let (mg, fg) = r.estimate_prepared(PhotonEstimate::Gather);
        let (ms, fs) = r.estimate_prepared(PhotonEstimate::Splat);
        assert_eq!(mg, ms, "{name}: gather and splat count different photons");
        assert!((fg - fs).abs() <= 1e-4 * fg.abs(), "{name}: flux sums {fg} vs {fs}");
        eprintln!("{name} footprint_scale {footprint_scale}: {mg} photon–point pairs");
        let mut group = c.benchmark_group(format!("photon_estimate/{name}/footprint_scale={footprint_scale}"));
        group.sample_size(10).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
        group.throughput(Throughput::Elements(PHOTONS as u64));
        for estimate in [PhotonEstimate::Gather, PhotonEstimate::Splat] {
            group.bench_function(estimate.name(), |b| b.iter(|| black_box(r.estimate_prepared(estimate))));
        }
        group.finish();
    }
}

criterion_group!(benches, estimates);
criterion_main!(benches);
