//! Bounded memory over many passes (issue #4, item 8; the pbrt-v3 SPPM failure grew without
//! bound because per-pass arenas were never reset): a counting global allocator measures the
//! heap's peak while 1 000 tiny passes run through `render::run`, and the peak
//! after pass 1 000 must stay within a small constant of the peak after pass 10.
//!
//! One test in this file on purpose: the allocator is process-wide, and a second test running
//! in parallel would add its own allocations to the count.
//!
//! The heap is measured with the passes on a one-thread pool: with more threads, rayon's own
//! job queues (crossbeam deques, which grow when work piles up and do not shrink) make the
//! count depend on how the scheduler split the work — on a loaded machine sppm's live heap
//! grew by 3.7 KB between passes 10 and 1000 that way, none of it caustic's. caustic's own
//! per-pass buffers ([`ProgressiveRenderer::buffer_bytes`]: photons, grid, tracer chunks, ppm's
//! hit points) are checked on the default pool as well: their capacities must depend on the
//! settings only — equal after pass 10 and pass 1000, and equal to the one-thread run's.

use caustic::estimator::ProgressiveEstimator;
use caustic::progressive::{ProgressiveMethod, ProgressiveRenderer};
use caustic::render::{run, RunOptions};
use caustic::scene::xml::LoadOptions;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(bytes: usize) {
    let now = CURRENT.fetch_add(bytes, Ordering::SeqCst) + bytes;
    PEAK.fetch_max(now, Ordering::SeqCst);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(layout);
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        CURRENT.fetch_sub(layout.size(), Ordering::SeqCst);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = System.realloc(ptr, layout, new_size);
        if !p.is_null() {
            CURRENT.fetch_sub(layout.size(), Ordering::SeqCst);
            grew(new_size);
        }
        p
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The default scene at 8×8 pixels with `photons` photon paths per pass.
fn tiny_scene(method: ProgressiveMethod, photons: u32) -> caustic::job::Loaded {
    tiny_scene_with(method, photons, "")
}

/// [`tiny_scene`] with more integrator parameters (XML elements).
fn tiny_scene_with(method: ProgressiveMethod, photons: u32, extra: &str) -> caustic::job::Loaded {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell_caustic.xml");
    let xml = std::fs::read_to_string(&path).unwrap();
    let a = xml.find("<integrator").unwrap();
    let b = xml.find("</integrator>").unwrap() + "</integrator>".len();
    let ppm_samples = if method == ProgressiveMethod::Ppm { "<integer name=\"ppm_samples\" value=\"2\"/>" } else { "" };
    let xml = format!(
        "{}<integrator type=\"{}\"><integer name=\"photons_per_pass\" value=\"{photons}\"/>{ppm_samples}{extra}</integrator>{}",
        &xml[..a],
        method.name(),
        &xml[b..]
    );
    let opts = LoadOptions { defaults: vec![("res".into(), "8".into())] };
    caustic::job::load_str(&xml, "tiny.xml", path.parent().unwrap(), &opts, &Default::default()).unwrap()
}

/// Runs passes up to `total` through the driver; returns the heap's peak afterwards.
fn run_to(renderer: &mut ProgressiveEstimator, total: u32) -> usize {
    let opts = RunOptions { until: Some(total), ..Default::default() };
    let before = renderer.renderer.state().passes;
    let r = run(renderer, &opts, &mut |_, _| {});
    assert_eq!(r.passes_this_run, total - before);
    assert!(!r.interrupted);
    assert_eq!(renderer.renderer.state().passes, total);
    PEAK.load(Ordering::SeqCst)
}

#[test]
fn peak_memory_does_not_grow_with_the_number_of_passes() {
    // A warm-up pass starts rayon's pool and any lazily allocated statics before measuring.
    let warm = tiny_scene(ProgressiveMethod::Sppm, 64);
    let mut r = ProgressiveRenderer::new(&warm.scene, warm_settings(&warm), 1);
    r.run_pass(None).unwrap();
    drop(r);

    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (warm_scene, warm_s) = (&warm.scene, warm_settings(&warm));
    one.install(|| {
        let mut r = ProgressiveRenderer::new(warm_scene, warm_s, 1);
        r.run_pass(None).unwrap();
    });

    let mut report = Vec::new();
    // The three methods, and sppm with photon differentials (their footprint buffers and BVH).
    let differential = r#"<string name="kernel" value="differential"/>"#;
    for (method, extra) in [
        (ProgressiveMethod::Sppm, ""),
        (ProgressiveMethod::Ppm, ""),
        (ProgressiveMethod::Pppm, ""),
        (ProgressiveMethod::Sppm, differential),
    ] {
        let scene = tiny_scene_with(method, 64, extra);
        let settings = warm_settings(&scene);
        assert_eq!(settings.method, method);
        let label = format!("{}{}", method.name(), if extra.is_empty() { "" } else { " (kernel = differential)" });
        // caustic's own buffers on the default pool: capacities from the settings alone.
        let mut pooled = ProgressiveEstimator::new(ProgressiveRenderer::new(&scene.scene, settings.clone(), 7), 0);
        run_to(&mut pooled, 10);
        let bytes10 = pooled.renderer.buffer_bytes();
        run_to(&mut pooled, 1000);
        let bytes1000 = pooled.renderer.buffer_bytes();
        drop(pooled);
        let mut renderer = ProgressiveEstimator::new(ProgressiveRenderer::new(&scene.scene, settings, 7), 0);
        // Measure the passes only: the peak restarts from what is allocated now.
        PEAK.store(CURRENT.load(Ordering::SeqCst), Ordering::SeqCst);
        let base = CURRENT.load(Ordering::SeqCst);
        let peak10 = one.install(|| run_to(&mut renderer, 10));
        let live10 = CURRENT.load(Ordering::SeqCst);
        let peak1000 = one.install(|| run_to(&mut renderer, 1000));
        let live1000 = CURRENT.load(Ordering::SeqCst);
        let one_thread_bytes = renderer.renderer.buffer_bytes();
        assert_eq!(
            (bytes10, bytes1000),
            (bytes10, bytes10),
            "{}: the renderer's buffers grew between pass 10 and pass 1000",
            label
        );
        assert_eq!(bytes10, one_thread_bytes, "{}: the renderer's buffers depend on the thread count", label);
        let line = format!(
            "{}: heap before the passes {base} B; peak after pass 10 {peak10} B, after pass 1000 {peak1000} B \
             (+{} B); live after pass 10 {live10} B, after pass 1000 {live1000} B (+{} B)",
            label,
            peak1000 as i64 - peak10 as i64,
            live1000 as i64 - live10 as i64
        );
        eprintln!("{line}");
        // A small constant: 4 KiB or 1 % of the peak, whichever is larger.
        let slack = 4096.max(peak10 / 100);
        assert!(peak1000 <= peak10 + slack, "peak grows with passes: {line}");
        assert!(live1000 <= live10 + slack, "live heap grows with passes: {line}");
        report.push(line);
        drop(renderer);
    }
    assert_eq!(report.len(), 4);
}

fn warm_settings(scene: &caustic::job::Loaded) -> caustic::progressive::ProgressiveSettings {
    match &scene.job.integrator {
        caustic::integrator::IntegratorSettings::Progressive(p) => p.clone(),
        other => panic!("expected a progressive integrator, got '{}'", other.name()),
    }
}
