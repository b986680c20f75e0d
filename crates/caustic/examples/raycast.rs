//! Ray-casting throughput of the BVH, for `bench/embree_compare.py`.
//!
//! ```text
//! raycast MESH.ply RAYS.bin [--threads N]
//! ```
//! MESH.ply: binary little-endian PLY with `float x, y, z` vertex properties and a `face`
//! element `list uchar int vertex_indices` (triangles; larger polygons are fanned).
//! RAYS.bin: little-endian u64 count, then count × 6 f32 (ox oy oz dx dy dz).
//! Builds the BVH (timed), casts every ray with `Accel::intersect` (timed; one thread unless
//! `--threads` says otherwise) and prints one JSON line.

use caustic::accel::Accel;
use caustic::geometry::Ray;
use caustic::math::Transform;
use caustic::shape::{Geometry, Shape, TriangleMesh};
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;

type Result<T> = std::result::Result<T, String>;

fn main() {
    if let Err(e) = run() {
        eprintln!("raycast: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut paths = Vec::new();
    let mut threads = 1usize;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--threads" {
            threads = it
                .next()
                .and_then(|s| s.parse().ok())
                .filter(|&n| n > 0)
                .ok_or("--threads needs a positive integer")?;
        } else {
            paths.push(a.as_str());
        }
    }
    let [mesh_path, rays_path] = paths[..] else {
        return Err("usage: raycast MESH.ply RAYS.bin [--threads N]".into());
    };
    let (positions, indices) = read_ply(mesh_path)?;
    let rays = read_rays(rays_path)?;
    let mesh = TriangleMesh::new(positions, Vec::new(), Vec::new(), indices, &Transform::IDENTITY, true, false)
        .map_err(|e| format!("{mesh_path}: {e}"))?
        .mesh;
    let shapes = vec![Shape::new(Geometry::Mesh(mesh), 0, "mesh")];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;

    let start = Instant::now();
    let accel = pool.install(|| Accel::build(&shapes));
    let build_s = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let hits: usize = if threads == 1 {
        rays.iter().filter(|r| accel.intersect(&shapes, r).is_some()).count()
    } else {
        pool.install(|| rays.par_iter().filter(|r| accel.intersect(&shapes, r).is_some()).count())
    };
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "{{\"build_s\": {build_s:.6}, \"rays\": {}, \"seconds\": {seconds:.6}, \"rays_per_s\": {:.1}, \"hits\": {hits}, \"threads\": {threads}}}",
        rays.len(),
        rays.len() as f64 / seconds.max(1e-12)
    );
    Ok(())
}

fn read_rays(path: &str) -> Result<Vec<Ray>> {
    let data = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let count = data.get(..8).map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8]))).ok_or(format!("{path}: too short"))?;
    let body = &data[8..];
    if (body.len() as u64) != count.saturating_mul(24) {
        return Err(format!("{path}: header says {count} rays but the file holds {} bytes of rays", body.len()));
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

/// Size in bytes of a PLY scalar type.
fn ply_size(ty: &str) -> Option<usize> {
    Some(match ty {
        "char" | "uchar" | "int8" | "uint8" => 1,
        "short" | "ushort" | "int16" | "uint16" => 2,
        "int" | "uint" | "float" | "int32" | "uint32" | "float32" => 4,
        "double" | "float64" => 8,
        _ => return None,
    })
}

/// A tiny reader for the binary little-endian PLY written by `bench/gen_bumpy_sphere.py`.
fn read_ply(path: &str) -> Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    let data = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let err = |m: &str| format!("{path}: {m}");
    let end = b"end_header\n";
    let header_len =
        data.windows(end.len()).position(|w| w == end).ok_or_else(|| err("no end_header"))? + end.len();
    let header = std::str::from_utf8(&data[..header_len]).map_err(|_| err("header is not text"))?;
    let (mut nv, mut nf) = (0usize, 0usize);
    let mut element = "";
    let mut vertex_props: Vec<(String, usize)> = Vec::new();
    let mut face_list: Option<(usize, usize)> = None;
    for line in header.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["format", f, ..] if *f != "binary_little_endian" => return Err(err("only binary_little_endian PLY is supported")),
            ["element", name, n] => {
                element = if *name == "vertex" || *name == "face" { name } else { "" };
                let n: usize = n.parse().map_err(|_| err("bad element count"))?;
                match *name {
                    "vertex" => nv = n,
                    "face" => nf = n,
                    _ if n > 0 => return Err(err("only vertex and face elements are supported")),
                    _ => {}
                }
            }
            ["property", "list", count_ty, idx_ty, _] if element == "face" => {
                let c = ply_size(count_ty).ok_or_else(|| err("bad list count type"))?;
                let i = ply_size(idx_ty).filter(|&s| s == 4).ok_or_else(|| err("face indices must be 32-bit"))?;
                face_list = Some((c, i));
            }
            ["property", ty, name] if element == "vertex" => {
                vertex_props.push((name.to_string(), ply_size(ty).ok_or_else(|| err("bad vertex property type"))?));
            }
            ["property", ..] if element == "face" => return Err(err("faces may only hold vertex_indices")),
            _ => {}
        }
    }
    let stride: usize = vertex_props.iter().map(|p| p.1).sum();
    let offset_of = |n: &str| -> Result<usize> {
        let i = vertex_props.iter().position(|p| p.0 == n && p.1 == 4).ok_or_else(|| err("vertex needs float x, y, z"))?;
        Ok(vertex_props[..i].iter().map(|p| p.1).sum())
    };
    let (ox, oy, oz) = (offset_of("x")?, offset_of("y")?, offset_of("z")?);
    let vbytes = data.get(header_len..header_len + nv * stride).ok_or_else(|| err("truncated vertices"))?;
    let f = |b: &[u8], o: usize| f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
    let positions: Vec<Vec3> =
        vbytes.chunks_exact(stride.max(1)).map(|v| Vec3::new(f(v, ox), f(v, oy), f(v, oz))).collect();
    let (count_size, _) = face_list.ok_or_else(|| err("no face vertex_indices list"))?;
    let mut at = header_len + nv * stride;
    let mut indices = Vec::with_capacity(nf);
    for _ in 0..nf {
        let c = data.get(at..at + count_size).ok_or_else(|| err("truncated faces"))?;
        let n = c.iter().rev().fold(0usize, |acc, &b| acc << 8 | b as usize);
        at += count_size;
        let idx = data.get(at..at + 4 * n).ok_or_else(|| err("truncated faces"))?;
        at += 4 * n;
        let id = |k: usize| u32::from_le_bytes([idx[4 * k], idx[4 * k + 1], idx[4 * k + 2], idx[4 * k + 3]]);
        for k in 2..n {
            indices.push([id(0), id(k - 1), id(k)]);
        }
    }
    Ok((positions, indices))
}
