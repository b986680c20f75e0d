//! Photon-map memory: a counting global allocator (wrapping `std::alloc::System`, tracking the
//! current and the peak heap bytes) measures the peak heap while photons are traced and while
//! [`KdTree::build`] balances them, and checks `memory_bytes()` against 24 bytes per photon.
//!
//! Bounds, with n photons of 24 bytes:
//! * `KdTree::build` may allocate at most n/8 bytes (its bitset) beyond what the caller holds
//!   when it calls (the input `Vec`, which `build` consumes and balances in place), plus 4 MiB;
//!   the absolute peak is then input + bitset, 1.005 · 24 n. The test prints both.
//! * After the build the heap holds the tree alone: 24 n (+ 4 MiB), and `memory_bytes()` = 24 n.
//! * Tracing n photons (batches of 16 384 paths) peaks at 1.25 · 24 n + 8 MiB.
//!
//! Measured (release, 2 cores): 2·10⁶ synthetic photons 45.8 MiB, build increment 0.3 MiB
//! (0.01×), absolute peak 46.0 MiB (1.01×); 10⁶ traced photons 22.9 MiB, tracing peak 23.8 MiB
//! (1.04×). (Before the in-place build the increment was one copy, 1.00×, and the peak 2.00×.)
//! The default cases take about 4 s together; 10⁷ synthetic photons (228.9 MiB, build peak
//! 230.1 MiB, about 3.3 s; `#[ignore]`d) run with
//! `cargo test --release -p caustic --test photon_memory -- --ignored`.

use caustic::math::Color;
use caustic::photon::{trace_photons, KdTree, Photon, PhotonTraceSettings};
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::{load_str, LoadOptions};
use glam::Vec3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

const PHOTON_BYTES: usize = 24;
const MB: usize = 1 << 20;

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

#[inline]
fn grow(n: usize) {
    let now = CURRENT.fetch_add(n, Ordering::Relaxed) + n;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

#[inline]
fn shrink(n: usize) {
    CURRENT.fetch_sub(n, Ordering::Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grow(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grow(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        shrink(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            // Counted as if old and new block coexisted for a moment (a copying realloc).
            grow(new_size);
            shrink(layout.size());
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The tests share the counters: one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

fn current() -> usize {
    CURRENT.load(Ordering::Relaxed)
}

/// Starts a peak measurement at the current heap level.
fn reset_peak() -> usize {
    let now = current();
    PEAK.store(now, Ordering::Relaxed);
    now
}

fn peak() -> usize {
    PEAK.load(Ordering::Relaxed)
}

fn mb(bytes: usize) -> f64 {
    bytes as f64 / MB as f64
}

/// n photons at pseudo-random positions in the unit cube (a 64-bit LCG: fast and reproducible).
fn synthetic_photons(n: usize) -> Vec<Photon> {
    let mut state = 0x853c_49e6_748f_ea9bu64;
    let mut next = move || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let p = Vec3::new(next(), next(), next());
            Photon::new(p, Vec3::Z, Vec3::Z, Color::splat(1e-6), 1)
        })
        .collect()
}

/// Builds the tree over `photons` and checks the bounds in the module documentation. Returns
/// (increment of the peak during the build over the level at the call, absolute peak over the
/// level before the photons existed) in bytes.
fn check_build(photons: Vec<Photon>, before_photons: usize) -> (usize, usize) {
    let n = photons.len();
    let data = n * PHOTON_BYTES;
    let at_call = reset_peak();
    let tree = KdTree::build(photons);
    let build_peak = peak();
    let after = current();
    let increment = build_peak - at_call;
    let absolute = build_peak - before_photons;
    println!(
        "{n} photons ({:.1} MB): build peak {:.1} MB above the heap at the call ({:.2}× the photons), \
         {:.1} MB above the heap before the photons ({:.2}×); tree {:.1} MB, memory_bytes {:.1} MB",
        mb(data),
        mb(increment),
        increment as f64 / data as f64,
        mb(absolute),
        absolute as f64 / data as f64,
        mb(after.saturating_sub(before_photons)),
        mb(tree.memory_bytes()),
    );
    assert_eq!(tree.len(), n);
    assert_eq!(tree.memory_bytes(), data, "memory_bytes() must report 24 bytes per photon");
    assert!(
        increment <= n / 8 + 4 * MB,
        "KdTree::build allocated {:.1} MB beyond its input for {:.1} MB of photons",
        mb(increment),
        mb(data)
    );
    assert!(
        after.saturating_sub(before_photons) <= data + 4 * MB,
        "after the build the heap holds {:.1} MB for {:.1} MB of photons",
        mb(after.saturating_sub(before_photons)),
        mb(data)
    );
    (increment, absolute)
}

fn synthetic_case(n: usize) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let before = current();
    let photons = synthetic_photons(n);
    assert_eq!(photons.capacity(), n);
    check_build(photons, before);
}

#[test]
fn kd_tree_of_two_million_photons_stays_near_24_bytes_per_photon() {
    synthetic_case(2_000_000);
}

#[test]
#[ignore = "10⁷ photons: 230 MB of heap and about 4 s on 2 cores"]
fn kd_tree_of_ten_million_photons_stays_near_24_bytes_per_photon() {
    synthetic_case(10_000_000);
}

/// One million photons traced in the default scene (global map only): the tracer's peak, then
/// the build.
#[test]
fn traced_million_photon_map_stays_near_24_bytes_per_photon() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let scene = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, std::path::Path::new("."), &LoadOptions::default())
        .expect("default scene")
        .scene;
    let settings = PhotonTraceSettings {
        global_photons: 1_000_000,
        caustic_photons: 0,
        batch_paths: 16_384,
        ..PhotonTraceSettings::default()
    };
    let before = reset_peak();
    let maps = trace_photons(&scene, &settings, 0, None, None);
    let trace_peak = peak() - before;
    let n = maps.global.len();
    let data = n * PHOTON_BYTES;
    println!(
        "traced {n} photons ({:.1} MB) from {} paths: tracing peak {:.1} MB ({:.2}×), map capacity {} photons",
        mb(data),
        maps.global_emitted,
        mb(trace_peak),
        trace_peak as f64 / data as f64,
        maps.global.capacity()
    );
    assert!((1_000_000..1_000_100).contains(&n), "{n} photons");
    assert!(
        trace_peak <= data + data / 4 + 8 * MB,
        "tracing {:.1} MB of photons peaked at {:.1} MB",
        mb(data),
        mb(trace_peak)
    );
    check_build(maps.global, before);
}
