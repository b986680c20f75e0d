//! Photon tracing throughput on the built-in default scene (a Cornell box with a glass sphere):
//! photon paths traced per second, for the global and the caustic map filled together.

use caustic::photon::{trace_photons, PhotonTraceSettings};
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::{load_str, LoadOptions};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;

fn photon_trace(c: &mut Criterion) {
    let scene = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, Path::new("."), &LoadOptions::default())
        .expect("default scene")
        .scene;
    let mut group = c.benchmark_group("photon_trace");
    group.sample_size(10);
    for photons in [100_000usize, 400_000] {
        let settings = PhotonTraceSettings {
            global_photons: photons,
            caustic_photons: photons / 4,
            ..PhotonTraceSettings::default()
        };
        // Throughput in emitted photon paths: the count is a pure function of the settings.
        let paths = trace_photons(&scene, &settings, 0, None, None).stats.paths;
        group.throughput(Throughput::Elements(paths));
        group.bench_function(format!("cornell_caustic_{photons}_global"), |b| {
            b.iter(|| trace_photons(&scene, &settings, 0, None, None))
        });
    }
    group.finish();
}

criterion_group!(benches, photon_trace);
criterion_main!(benches);
