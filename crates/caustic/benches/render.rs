//! End-to-end path tracing throughput on the built-in default scene (samples/s).
//! The Mitsuba 3 comparison on the identical XML is `bench/mitsuba_compare.py bench`.

use caustic::job::{load_str, Overrides};
use caustic::render::{render, RenderOptions};
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::LoadOptions;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;

fn path_tracer(c: &mut Criterion) {
    let mut group = c.benchmark_group("render_path");
    group.sample_size(10);
    for res in [64u32, 128] {
        let opts = LoadOptions { defaults: vec![("res".into(), res.to_string())] };
        let l = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, Path::new("."), &opts, &Overrides::default())
            .expect("default scene");
        let scene = l.scene;
        let integrator =
            caustic::job::registry::pixel_integrator(&scene, &l.job.integrator, l.job.seed).expect("a path tracer");
        let spp = 4;
        group.throughput(Throughput::Elements(res as u64 * res as u64 * spp as u64));
        group.bench_function(format!("cornell_caustic_{res}x{res}_{spp}spp"), |b| {
            b.iter(|| render(&scene, &integrator, &RenderOptions::new(spp, 1)))
        });
    }
    group.finish();
}

criterion_group!(benches, path_tracer);
criterion_main!(benches);
