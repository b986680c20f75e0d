#!/usr/bin/env python3
"""Photon differentials vs the k-nearest caustic map at equal photon count (issue 18).

  python3 bench/photon_differentials.py [--scene scenes/glass_ball_focus.xml] [--res 256]
      [--photons 250000] [--ref-factor 40] [--spp 4] [--threads 2] [--ks 15,30,60,120,250]
      [--define ball_y=-0.7]

The caustic alone is isolated exactly: every render is `photonmapper` with no final gather
(gather_samples=0, glossy_samples=0, irradiance_cache=false), and the caustic image is the
render with N caustic photons minus the same render (same seed, same camera samples, same
direct-light samples) with caustic_photons=0. The reference caustic is the same difference with
`--ref-factor` × N photons, twice: A with the k-NN estimate at k = 30 (its blur radius shrinks
with the photon density), B with the differential kernel at scale 4; each leans towards its own
kernel's shape, so both are reported. Measured against them at N photons:
* relative MSE, mean((x − ref)² / (ref² + 1e-2)) over the image (issue 18's measure),
* edge width: on the row and on the column through the reference caustic's peak, the 10–90 %
  rise distance in pixels of each of the four flanks (linear interpolation), averaged.
Runs: the k-NN caustic at every k of `--ks` (default caustic_lookup_radius), the differential
kernel at every differential_scale of `--scales`. Renders are cached under
target/photon_differentials/ (delete it to rerun).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
from equal_time import read_pfm, rel_mse  # noqa: E402

OUT = common.REPO_ROOT / "target" / "photon_differentials"
BASE = "gather_samples=0,glossy_samples=0,irradiance_cache=false"
# Scene parameters (`--define NAME=VALUE`), part of the renders' cache names.
DEFINES: list[str] = []


def render(binary, scene, res, spp, threads, seed, params: str, name: str):
    import subprocess

    out = OUT / f"{name}.pfm"
    if out.exists():
        return read_pfm(out), None
    cmd = [str(binary), "render", str(scene), "-D", f"res={res}", "--spp", str(spp), "--integrator",
           "photonmapper", "--seed", str(seed), "--threads", str(threads), "--quiet", "-o", str(out)]
    for d in DEFINES:
        cmd += ["-D", d]
    for p in filter(None, (BASE + "," + params).split(",")):
        cmd += ["-P", p]
    import time
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    return read_pfm(out), time.perf_counter() - t0


def rise_width(profile, lo=0.1, hi=0.9) -> list[float]:
    """10-90 % rise distances (pixels) of the two flanks of a 1-D peak profile."""
    import numpy as np

    p = np.asarray(profile, dtype=np.float64)
    i0 = int(np.argmax(p))
    peak = p[i0]
    base = min(p.min(), 0.0)
    widths = []
    for step in (-1, 1):
        def cross(level):
            target = base + level * (peak - base)
            i = i0
            while 0 <= i + step < len(p) and p[i + step] > target:
                i += step
            if not (0 <= i + step < len(p)):
                return float(i)
            a, b = p[i], p[i + step]
            return i + step * (a - target) / max(a - b, 1e-30)
        widths.append(abs(cross(hi) - cross(lo)))
    return widths


def edge_width(img, ref) -> float:
    import numpy as np

    lum = img.mean(axis=2)
    r = ref.mean(axis=2)
    y, x = np.unravel_index(int(np.argmax(r)), r.shape)
    return float(np.mean(rise_width(lum[y, :]) + rise_width(lum[:, x])))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=str(common.REPO_ROOT / "scenes" / "glass_ball_focus.xml"))
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--photons", type=int, default=250_000)
    ap.add_argument("--ref-factor", type=int, default=40)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--ks", default="15,30,60,120,250")
    ap.add_argument("--scales", default="1,2,4,8,16")
    ap.add_argument("--binary")
    ap.add_argument("--define", action="append", default=[], help="scene parameter NAME=VALUE (repeatable)")
    args = ap.parse_args()
    DEFINES.extend(args.define)
    import numpy as np

    binary = common.ensure_caustic_binary(args.binary)
    OUT.mkdir(parents=True, exist_ok=True)
    tag = "_".join([Path(args.scene).stem, *(d.replace("=", "") for d in args.define), str(args.res), str(args.spp),
                    str(args.seed)])
    common.log("renders under " + common.rel(OUT))
    run = lambda params, name: render(binary, args.scene, args.res, args.spp, args.threads, args.seed, params, f"{tag}_{name}")
    base, _ = run("caustic_photons=0", "none")
    n_ref = args.photons * args.ref_factor
    ref_img, t = run(f"caustic_photons={n_ref},lookup_size=30", f"ref_{n_ref}")
    ref = ref_img - base
    common.log(f"reference A (k-NN): {n_ref} photons, k = 30 ({t and f'{t:.1f} s'}); caustic mean {ref.mean():.5f}")
    ref_b_img, t = run(f"caustic_photons={n_ref},caustic_kernel=differential,differential_scale=4", f"refd_{n_ref}")
    ref_b = ref_b_img - base
    common.log(f"reference B (differential, scale 4): {n_ref} photons ({t and f'{t:.1f} s'}); "
               f"caustic mean {ref_b.mean():.5f}; relMSE(A, B) {rel_mse(ref_b, ref):.3e}")
    rows = []
    n = args.photons
    def row(name, c, t):
        rows.append((name, rel_mse(c, ref), rel_mse(c, ref_b), edge_width(c, ref), c.mean() / ref.mean(), t))
    for k in [int(k) for k in args.ks.split(",")]:
        img, t = run(f"caustic_photons={n},lookup_size={k}", f"knn_{n}_{k}")
        row(f"k-NN, k = {k}", img - base, t)
    for s in [float(s) for s in args.scales.split(",")]:
        img, t = run(f"caustic_photons={n},caustic_kernel=differential,differential_scale={s}", f"diff_{n}_{s}")
        row(f"differential, scale {s:g}", img - base, t)
    print(f"\n{Path(args.scene).name}, {args.res}², {args.spp} spp, {n} caustic photons, seed {args.seed}; "
          f"references: {n_ref} photons, A k-NN k = 30 (edge width {edge_width(ref, ref):.2f} px), "
          f"B differential scale 4 (edge width {edge_width(ref_b, ref):.2f} px)\n")
    print("| caustic estimate | relative MSE vs A | vs B | edge width 10–90 % (px) | mean / A | render s |")
    print("|---|---|---|---|---|---|")
    for name, e, eb, w, m, t in rows:
        print(f"| {name} | {e:.3e} | {eb:.3e} | {w:.2f} | {m:.4f} | {t and f'{t:.1f}' or 'cached'} |")
    for col, label in ((1, "A"), (2, "B")):
        best_knn = min(r[col] for r in rows if r[0].startswith("k-NN"))
        best_diff = min(rows, key=lambda r: r[col] if r[0].startswith("diff") else float("inf"))
        ratio = best_diff[col] / best_knn
        print(f"reference {label}: best differential ({best_diff[0]}) / best k-NN relative MSE: {ratio:.3f} "
              f"({'meets' if ratio <= 0.5 else 'misses'} the ≤ 1/2 target)")


if __name__ == "__main__":
    main()
