//! Ray-casting throughput of the BVH, for `bench/embree_compare.py`.
//!
//! ```text
//! raycast MESH.ply RAYS.bin [--threads N] [--repeat N]
//! ```
//! MESH.ply: a PLY mesh (read by `caustic::scene::mesh_io`; the benchmark writes binary
//! little-endian float x, y, z and `list uchar int vertex_indices`).
//! RAYS.bin: little-endian u64 count, then count × 6 f32 (ox oy oz dx dy dz), t in [0, ∞).
//!
//! Builds the BVH (timed, on `--threads` threads), casts every ray with `Accel::intersect`
//! `--repeat` times (default 3, the best time is reported, as the script does for Embree;
//! single-threaded unless `--threads` says otherwise) and prints one JSON line:
//! `{"build_s": .., "rays": .., "seconds": .., "rays_per_s": .., "hits": .., "threads": 1}`.

use caustic::accel::Accel;
use caustic::geometry::Ray;
use caustic::math::Transform;
use caustic::scene::mesh_io::read_ply;
use caustic::shape::{Geometry, Shape, TriangleMesh};
use glam::Vec3;
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

fn main() {
    if let Err(e) = run() {
        eprintln!("raycast: {e}");
        std::process::exit(1);
    }
}

struct Args {
    mesh: String,
    rays: String,
    threads: usize,
    repeat: usize,
}

fn parse_args() -> Result<Args, String> {
    let usage = "usage: raycast MESH.ply RAYS.bin [--threads N] [--repeat N]";
    let mut paths = Vec::new();
    let (mut threads, mut repeat) = (1, 3);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut count = |name: &str| {
            it.next()
                .and_then(|s| s.parse::<usize>().ok())
                .filter(|&n| n > 0)
                .ok_or(format!("{name} needs a positive integer"))
        };
        match a.as_str() {
            "--threads" => threads = count("--threads")?,
            "--repeat" => repeat = count("--repeat")?,
            "-h" | "--help" => return Err(usage.into()),
            _ => paths.push(a),
        }
    }
    let [mesh, rays]: [String; 2] = paths.try_into().map_err(|_| usage.to_string())?;
    Ok(Args { mesh, rays, threads, repeat })
}

fn run() -> Result<(), String> {
    let args = parse_args()?;
    let data = read_ply(Path::new(&args.mesh)).map_err(|e| e.to_string())?;
    let rays = read_rays(&args.rays)?;
    let mesh =
        TriangleMesh::new(data.positions, Vec::new(), Vec::new(), data.indices, &Transform::IDENTITY, true, false)
            .map_err(|e| format!("{}: {e}", args.mesh))?
            .mesh;
    let shapes = vec![Shape::new(Geometry::Mesh(mesh), 0, "mesh")];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build().map_err(|e| e.to_string())?;

    let start = Instant::now();
    let accel = pool.install(|| Accel::build(&shapes));
    let build_s = start.elapsed().as_secs_f64();

    let cast = || -> usize {
        if args.threads == 1 {
            rays.iter().filter(|r| accel.intersect(&shapes, r).is_some()).count()
        } else {
            pool.install(|| rays.par_iter().filter(|r| accel.intersect(&shapes, r).is_some()).count())
        }
    };
    let (mut seconds, mut hits) = (f64::INFINITY, 0);
    for _ in 0..args.repeat {
        let start = Instant::now();
        hits = cast();
        seconds = seconds.min(start.elapsed().as_secs_f64());
    }
    println!(
        "{{\"build_s\": {build_s:.6}, \"rays\": {}, \"seconds\": {seconds:.6}, \"rays_per_s\": {:.1}, \"hits\": {hits}, \"threads\": {}}}",
        rays.len(),
        rays.len() as f64 / seconds.max(1e-12),
        args.threads
    );
    Ok(())
}

fn read_rays(path: &str) -> Result<Vec<Ray>, String> {
    let data = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let (head, body) = data.split_at_checked(8).ok_or(format!("{path}: shorter than its 8-byte header"))?;
    let count = u64::from_le_bytes(head.try_into().map_err(|_| format!("{path}: bad header"))?);
    if body.len() as u64 != count.saturating_mul(24) {
        return Err(format!("{path}: the header says {count} rays but {} bytes of rays follow", body.len()));
    }
    let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    Ok(body
        .chunks_exact(24)
        .map(|c| {
            let v: [f32; 6] = std::array::from_fn(|i| f(&c[4 * i..]));
            Ray::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]))
        })
        .collect())
}
