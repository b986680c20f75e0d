#!/usr/bin/env python3
"""Generate the "bumpy sphere" benchmark mesh as a binary little-endian PLY.

    r(theta, phi) = 1 + 0.05 * sin(17 theta) * cos(13 phi)

on a 500 x 1000 (theta x phi) grid: theta_i = pi * i / 500 (i = 0..500),
phi_j = 2 pi * j / 1000 (j = 0..999, wrapping). The two poles are single
vertices joined to the first/last ring by triangle fans, so there are no
degenerate triangles: 2 + 499 * 1000 = 499 002 vertices and
2 * 1000 + 2 * 498 * 1000 = 998 000 triangles (~1 M), wound counter-clockwise
seen from outside (outward geometric normals).

PLY layout: `property float x/y/z` per vertex and
`element face` with `property list uchar int vertex_indices`.

Usage:
    python3 bench/gen_bumpy_sphere.py [OUT.ply] [--n-theta 500] [--n-phi 1000]
Default output: scenes/mesh/bumpy_sphere.ply (relative to the repository root;
a generated file, not committed). Runs inside bench/.venv (created on demand)
because it needs numpy. Other scripts import `bumpy_sphere()` / `write_ply()`.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

DEFAULT_OUT = common.REPO_ROOT / "scenes" / "mesh" / "bumpy_sphere.ply"


def bumpy_sphere(n_theta: int = 500, n_phi: int = 1000, amplitude: float = 0.05,
                 k_theta: int = 17, k_phi: int = 13):
    """Return (vertices float32 (V, 3), faces int32 (F, 3))."""
    import numpy as np

    if n_theta < 2 or n_phi < 3:
        raise ValueError("need n_theta >= 2 and n_phi >= 3")
    theta = np.pi * np.arange(1, n_theta, dtype=np.float64) / n_theta      # interior rings
    phi = 2.0 * np.pi * np.arange(n_phi, dtype=np.float64) / n_phi
    T, P = np.meshgrid(theta, phi, indexing="ij")                          # (n_theta-1, n_phi)
    r = 1.0 + amplitude * np.sin(k_theta * T) * np.cos(k_phi * P)
    st = np.sin(T)
    ring = np.stack([r * st * np.cos(P), r * st * np.sin(P), r * np.cos(T)], axis=-1)
    r_south = 1.0 + amplitude * np.sin(k_theta * np.pi)  # cos(k_phi*phi) irrelevant: sin ~ 0
    vertices = np.concatenate([
        np.array([[0.0, 0.0, 1.0]]),                  # 0: north pole (theta = 0, r = 1)
        ring.reshape(-1, 3),                          # 1 + i*n_phi + j
        np.array([[0.0, 0.0, -r_south]]),             # last: south pole
    ]).astype(np.float32)

    n_rings = n_theta - 1
    north, south = 0, 1 + n_rings * n_phi
    j = np.arange(n_phi, dtype=np.int64)
    jn = (j + 1) % n_phi

    def vid(i, jj):
        return 1 + i * n_phi + jj

    cap_n = np.stack([np.full(n_phi, north), vid(0, j), vid(0, jn)], axis=-1)
    cap_s = np.stack([vid(n_rings - 1, j), np.full(n_phi, south), vid(n_rings - 1, jn)], axis=-1)
    i = np.arange(n_rings - 1, dtype=np.int64)[:, None]
    a, b = vid(i, j), vid(i + 1, j)            # (theta_i, phi_j), (theta_i+1, phi_j)
    c, d = vid(i, jn), vid(i + 1, jn)
    t1 = np.stack([a, b, c], axis=-1)          # d/dtheta x d/dphi = outward
    t2 = np.stack([b, d, c], axis=-1)
    band = np.stack([t1, t2], axis=2).reshape(-1, 3)
    faces = np.concatenate([cap_n, band, cap_s]).astype(np.int32)
    return vertices, faces


def write_ply(path, vertices, faces) -> None:
    """Write a binary little-endian PLY (float xyz, uchar/int face lists)."""
    import numpy as np

    v = np.ascontiguousarray(vertices, dtype="<f4")
    f = np.asarray(faces)
    rec = np.empty(len(f), dtype=np.dtype([("n", "u1"), ("idx", "<i4", (3,))]))  # packed, 13 B
    rec["n"] = 3
    rec["idx"] = f
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment caustic bench/gen_bumpy_sphere.py: r = 1 + 0.05 sin(17 theta) cos(13 phi)\n"
        f"element vertex {len(v)}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:
        fh.write(header.encode("ascii"))
        fh.write(v.tobytes())
        fh.write(rec.tobytes())


def main() -> int:
    common.ensure_venv_and_reexec(__file__)
    common.ensure_packages({"numpy": "numpy"})
    ap = argparse.ArgumentParser(description="write the bumpy-sphere PLY")
    ap.add_argument("out", nargs="?", default=str(DEFAULT_OUT))
    ap.add_argument("--n-theta", type=int, default=500)
    ap.add_argument("--n-phi", type=int, default=1000)
    args = ap.parse_args()
    t0 = time.perf_counter()
    v, f = bumpy_sphere(args.n_theta, args.n_phi)
    write_ply(args.out, v, f)
    print(f"wrote {common.rel(args.out)}: {len(v)} vertices, {len(f)} triangles "
          f"in {time.perf_counter() - t0:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
