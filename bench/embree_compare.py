#!/usr/bin/env python3
"""Ray-casting throughput: caustic's BVH vs Embree 4 (PyPI `embreex`), same mesh, same rays.

Builds the ~1 M-triangle bumpy sphere (bench/gen_bumpy_sphere.py) in memory,
generates two ray sets with a fixed seed and times Embree's BVH build and
closest-hit queries on one thread. The same mesh and rays are written to
    target/bench_rays/bumpy_sphere.ply
    target/bench_rays/incoherent.bin
    target/bench_rays/coherent.bin
(ray file: little-endian u64 count, then count x 6 f32: ox oy oz dx dy dz,
directions normalised) and handed to the caustic side,
    target/release/examples/raycast MESH.ply RAYS.bin
which prints one JSON line such as
    {"build_s": 0.9, "rays": 2000000, "seconds": 0.5, "rays_per_s": 4.0e6,
     "hits": 1234567, "threads": 1}
If that binary does not exist the script says so and prints Embree's numbers.

Ray sets (N = --rays, default 2 000 000):
  incoherent  origins uniform in [-1.5, 1.5]^3, directions uniform on the sphere
  coherent    pinhole at (0, 0, 4) looking at the origin (-z), fov 40 deg, a
              round(sqrt(N))^2 image grid in row-major order (1414^2 = 1 999 396)
Both use t in [0, inf) (embreex's run() uses tnear = 0, tfar = 1e37).

Single thread: unless --all-cores is given the process pins itself to one CPU
(os.sched_setaffinity) before importing embreex, so Embree's TBB build uses one
thread (embreex exposes no device config string); the caustic subprocess
inherits the affinity. embreex's `EmbreeScene.run` traces rays one by one
(rtcIntersect1) in a nogil loop, i.e. single-threaded regardless.

embreex API used (checked by introspection of embreex 4.4.0.post1):
    scene = embreex.rtcore_scene.EmbreeScene()
    embreex.mesh_construction.TriangleMesh(scene, vertices(V,3) f32, indices(F,3) i32)
    scene.run(origins(N,3) f32, dirs(N,3) f32, dists=None, query='INTERSECT', output=None)
      -> int32 primID per ray (-1 = miss); the BVH is committed on the first run();
      output=1 returns a dict (u, v, Ng, tfar, primID, geomID); query='DISTANCE' -> tfar.
The wrapper costs ~30 ns per ray on top of rtcIntersect1; it is measured on a
batch missing the root box and reported, with Embree's rate net of it.

Usage:
    python3 bench/embree_compare.py [--rays 2000000] [--seed 1] [--repeat 3]
        [--raycast target/release/examples/raycast] [--skip-caustic] [--json out.json]
Runs inside bench/.venv (created on demand, embreex + numpy pip-installed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
from common import log  # noqa: E402

OUT_DIR = common.REPO_ROOT / "target" / "bench_rays"
DEFAULT_RAYCAST = common.REPO_ROOT / "target" / "release" / "examples" / "raycast"


def incoherent_rays(n: int, seed: int):
    import numpy as np
    rng = np.random.default_rng(seed)
    o = rng.uniform(-1.5, 1.5, size=(n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o.astype(np.float32), d.astype(np.float32)


def coherent_rays(n: int, fov_deg: float = 40.0, eye=(0.0, 0.0, 4.0)):
    import numpy as np
    side = int(round(math.sqrt(n)))
    t = math.tan(math.radians(fov_deg) / 2.0)
    s = (2.0 * (np.arange(side) + 0.5) / side - 1.0) * t
    X, Y = np.meshgrid(s, -s)                         # row-major, top row first
    d = np.stack([X, Y, -np.ones_like(X)], axis=-1).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(np.asarray(eye, dtype=np.float64), d.shape)
    return np.ascontiguousarray(o, dtype=np.float32), d.astype(np.float32)


def write_rays(path: Path, o, d) -> None:
    import numpy as np
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.concatenate([o, d], axis=1).astype("<f4")
    with open(path, "wb") as f:
        f.write(np.uint64(len(data)).astype("<u8").tobytes())
        f.write(np.ascontiguousarray(data).tobytes())


def embree_build(vertices, faces):
    """Return (scene, seconds): mesh upload + BVH commit (committed on first run())."""
    import numpy as np
    from embreex import mesh_construction, rtcore_scene
    t0 = time.perf_counter()
    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, vertices, faces)
    scene.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32))  # commits
    dt = time.perf_counter() - t0
    return scene, dt


def embree_trace(scene, o, d, repeat: int):
    best, hits = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        prim = scene.run(o, d)                   # primID per ray, -1 on miss
        dt = time.perf_counter() - t0
        best = min(best, dt)
        hits = int((prim >= 0).sum())
    return best, hits


def run_raycast(binary: Path, mesh: Path, rays: Path):
    r = subprocess.run([str(binary), str(mesh), str(rays)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{common.rel(binary)} failed (rc={r.returncode}): "
                           f"{(r.stderr or r.stdout).strip()[-1500:]}")
    for line in reversed(r.stdout.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError(f"{common.rel(binary)} printed no JSON line: {r.stdout.strip()[-500:]}")


def main() -> int:
    common.ensure_venv_and_reexec(__file__)
    ap = argparse.ArgumentParser(description="caustic vs Embree ray casting")
    ap.add_argument("--rays", type=int, default=2_000_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=3, help="best of N Embree trace runs")
    ap.add_argument("--raycast", default=str(DEFAULT_RAYCAST), help="caustic raycast example")
    ap.add_argument("--skip-caustic", action="store_true")
    ap.add_argument("--all-cores", action="store_true",
                    help="do not pin to one CPU (Embree's build then uses all threads)")
    ap.add_argument("--out-dir", default=str(OUT_DIR))
    ap.add_argument("--json", help="write results as JSON")
    args = ap.parse_args()
    common.ensure_packages({"numpy": "numpy", "embreex": "embreex"})

    if not args.all_cores and hasattr(os, "sched_setaffinity"):
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        log(f"pinned to CPU {cpu} (single thread)")
    import numpy as np
    import importlib.metadata as md
    from gen_bumpy_sphere import bumpy_sphere, write_ply

    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    v, f = bumpy_sphere()
    mesh_path = out / "bumpy_sphere.ply"
    write_ply(mesh_path, v, f)
    sets = {"incoherent": incoherent_rays(args.rays, args.seed), "coherent": coherent_rays(args.rays)}
    paths = {}
    for name, (o, d) in sets.items():
        paths[name] = out / f"{name}.bin"
        write_rays(paths[name], o, d)
    log(f"mesh {len(f)} triangles + rays written to {common.rel(out)} "
        f"in {time.perf_counter() - t0:.1f} s")

    fi = f.astype(np.int32)
    build_s = float("inf")
    for _ in range(args.repeat):
        scene, dt = embree_build(v, fi)
        build_s = min(build_s, dt)
    emb = {"version": md.version("embreex"), "build_s": build_s, "triangles": int(len(f))}
    # Per-ray cost of the Python wrapper alone: a batch that misses the root box.
    o_miss = np.tile(np.float32([0, 0, 10]), (args.rays, 1))
    d_miss = np.tile(np.float32([0, 0, 1]), (args.rays, 1))
    wrap_s, _ = embree_trace(scene, o_miss, d_miss, args.repeat)
    emb["wrapper_s_per_ray"] = wrap_s / args.rays
    for name, (o, d) in sets.items():
        secs, hits = embree_trace(scene, o, d, args.repeat)
        net = max(secs - wrap_s * len(o) / args.rays, 1e-9)
        emb[name] = {"rays": int(len(o)), "seconds": secs, "rays_per_s": len(o) / secs,
                     "rays_per_s_minus_wrapper": len(o) / net, "hits": hits}
        log(f"embree {name}: {len(o) / secs / 1e6:.2f} M rays/s, {hits} hits")

    cau, cau_msg = None, ""
    binary = Path(args.raycast)
    if args.skip_caustic:
        cau_msg = "caustic side skipped (--skip-caustic)"
    elif not binary.exists():
        cau_msg = (f"caustic side not run: {common.rel(binary)} does not exist yet "
                   f"(build the `raycast` example with cargo build --release --example raycast)")
    else:
        try:
            cau = {name: run_raycast(binary, mesh_path, p) for name, p in paths.items()}
        except (RuntimeError, json.JSONDecodeError) as e:
            cau_msg = f"caustic side failed: {e}"
            cau = None

    print(f"bumpy sphere: {len(f)} triangles; {args.rays} rays per set; "
          f"embreex {emb['version']}; {'all cores' if args.all_cores else 'one CPU'}")
    print(f"{'metric':<28} {'Embree':>12} {'caustic':>12} {'caustic/Embree':>15}")

    def row(label, e, c, fmt, ratio=True):
        cs = format(c, fmt) if c is not None else "-"
        rs = f"{c / e:.3f}" if (ratio and c is not None and e) else "-"
        print(f"{label:<28} {format(e, fmt):>12} {cs:>12} {rs:>15}")

    c_build = min(x["build_s"] for x in cau.values()) if cau else None
    row("build (s)", emb["build_s"], c_build, ".3f")
    agree_all = True
    for name in sets:
        e = emb[name]
        c = cau[name] if cau else None
        row(f"{name} Mrays/s", e["rays_per_s"] / 1e6,
            c["rays_per_s"] / 1e6 if c else None, ".3f")
        row("  Embree minus wrapper", e["rays_per_s_minus_wrapper"] / 1e6,
            c["rays_per_s"] / 1e6 if c else None, ".3f")
        row(f"{name} hits", e["hits"], c["hits"] if c else None, "d", ratio=False)
        if c:
            rel = abs(c["hits"] - e["hits"]) / max(e["hits"], 1)
            ok = rel <= 1e-3 and c.get("rays") == e["rays"]
            agree_all &= ok
            c["hit_rel_diff"] = rel
            print(f"{'':<28} hit counts differ by {100 * rel:.4f} % -> "
                  f"{'OK' if ok else 'MISMATCH'} (tolerance 0.1 %"
                  f"{'' if c.get('rays') == e['rays'] else '; ray counts differ!'})")
    if cau:
        threads = {x.get("threads") for x in cau.values()}
        print(f"caustic threads reported: {sorted(threads, key=str)}")
    print(f"(Embree times include embreex's per-ray Python-wrapper cost, measured as "
          f"{1e9 * emb['wrapper_s_per_ray']:.0f} ns/ray on rays that miss the root box; "
          f"the 'minus wrapper' rows subtract it. Build = best of {args.repeat}: mesh upload + "
          f"commit; caustic's build_s is its own report.)")
    if cau_msg:
        print(cau_msg)
    if args.json:
        Path(args.json).write_text(json.dumps({"embree": emb, "caustic": cau,
                                               "note": cau_msg}, indent=2) + "\n")
    return 0 if (cau is None or agree_all) else 1


if __name__ == "__main__":
    sys.exit(main())
