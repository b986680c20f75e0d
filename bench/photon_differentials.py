#!/usr/bin/env python3
"""Photon differentials vs the k-nearest caustic map at equal photon count (issue 18).

  python3 bench/photon_differentials.py [--scene scenes/glass_ball_focus.xml] [--res 256]
      [--photons 250000] [--ref-factor 40] [--ref-k 30] [--ref-scale 4] [--spp 4] [--threads 2]
      [--ks 15,30,60,120,250] [--knn-variants 'kernel=gaussian,caustic_lookup_radius=0.1;...']
      [--scales 1,2,4,8,16] [--diff-variants 'differential_max_radius=0.1'] [--edge-res 1024]
      [--define ball_y=-0.7]

Issue 18's measure (bench/RESULTS.md, "A point light focused by a glass ball"):
  python3 bench/photon_differentials.py --scene bench/scenes/glass_ball_point.xml --spp 64
      --photons 25000 --ref-factor 2000 --ref-k 500 --ref-scale 16 --ks 8,15,30,60
      --knn-variants 'caustic_lookup_radius=0.1;kernel=gaussian,caustic_lookup_radius=0.1'
      --scales 4,6,8,12 --diff-variants differential_max_radius=0.1 --edge-res 1024

The caustic alone is isolated exactly: every render is `photonmapper` with no final gather
(gather_samples=0, glossy_samples=0, irradiance_cache=false), and the caustic image is the
render with N caustic photons minus the same render (same seed, same camera samples, same
direct-light samples) with caustic_photons=0. The reference caustic is the same difference with
`--ref-factor` × N photons, twice: A with the k-NN estimate at k = `--ref-k` (default 30; its blur
radius shrinks with the photon density, as √(k/N)), B with the differential kernel at scale
`--ref-scale` (default 4; blur ∝ scale/√N); each leans towards its own kernel's shape, so both
are reported. Their noise does not fall with N at a fixed k or scale (a k-nearest estimate's
relative variance is about 1/k at any density, a footprint estimate's about 1/scale²), so a
reference for few-photon runs wants a large k and scale (e.g. 500 and 16 at 50 M photons):
relMSE(A, B) bounds both references' noise and is printed. Measured against them at N photons:
* relative MSE, mean((x − ref)² / (ref² + 1e-2)) over the image (issue 18's measure),
* the same over the caustic's edge pixels only (where the reference jumps by > 30 % to a
  neighbour, `edge_pixels`): the error a blurred edge makes,
* light outside the edge (`edge_leak`): the share of the caustic's light in the two pixel rings
  just outside the reference caustic — what a kernel's blur moves across the edge,
* edge width: on the row and on the column through the reference caustic's peak, the 10–90 %
  rise distance in pixels of each of the four flanks (linear interpolation), averaged.
Runs: the k-NN caustic at every k of `--ks` (the renderer's defaults: cone kernel,
caustic_lookup_radius 0.025), again with each parameter set of `--knn-variants`, and the
differential kernel at every differential_scale of `--scales`, again with each parameter set of
`--diff-variants` (e.g. a larger `differential_max_radius`). With `--edge-res R` the
references and the best k-NN and differential runs (by relative MSE against A) are rendered
again, same photons, in an R × R image cropped to the caustic, and the outer edges' 10–90 %
rise is measured on every row through the caustic's bright part (rows whose reference maximum
exceeds 15 % of the caustic's), left and right of the reference row's centroid, and averaged:
at 256² a small caustic's edges are as wide as the pixel filter, whatever the kernel. Renders are cached under
target/photon_differentials/ (delete it to rerun).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
from equal_time import dilate, edge_mask, read_pfm, rel_mse  # noqa: E402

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


def edge_pixels(ref):
    """The caustic's edge pixels: where the reference caustic (luminance) jumps by more than 30 %
    to a 4-neighbour, among pixels above 1 % of its peak (equal_time.block_errors' edge rule)."""
    lum = ref.mean(axis=2)
    return edge_mask(lum) & (lum > 0.01 * lum.max())


def edge_leak(img, ref) -> float:
    """The share of the caustic's light that lies just outside its edge: the flux (luminance sum)
    in the two 4-connected pixel rings outside the reference caustic (pixels above 5 % of its
    peak), over the flux within four rings of it. A kernel that blurs the edge moves light from
    inside to there; the reference's own value is what a sharp edge gives at this resolution."""
    r = ref.mean(axis=2)
    inside = r > 0.05 * r.max()
    lum = img.mean(axis=2)
    return float(lum[dilate(inside, 2) & ~inside].sum() / lum[dilate(inside, 4)].sum())


def variant_tag(params: str) -> str:
    """A file-name part for a k-NN parameter set (caustic_lookup_radius=0.1 -> r0.1, kernel=cone -> cone)."""
    short = {"caustic_lookup_radius": "r", "kernel": "", "differential_max_radius": "max", "differential_min_radius": "min"}
    return "_".join(short.get(k, k) + v for k, v in (kv.split("=", 1) for kv in params.split(",")))


def outer_edge_width(profile, split: int, lo=0.1, hi=0.9) -> list[float]:
    """10-90 % rise distances (pixels) of a caustic's two outer edges on a 1-D profile through it,
    split at `split` into a left and a right half: walking in from each end, where the profile
    first crosses lo and hi of the largest value on that half (so a bright rim and a dimmer
    interior measure the rim's outer edge)."""
    import numpy as np

    p = np.asarray(profile, dtype=np.float64)
    widths = []
    for half in (p[:split], p[split:][::-1]):
        m = half.max() if len(half) else 0.0
        if m <= 0:
            continue
        def first(level):
            i = int(np.argmax(half > level * m))
            if i == 0:
                return 0.0
            a, b = half[i - 1], half[i]
            return i - 1 + (level * m - a) / max(b - a, 1e-30)
        widths.append(first(hi) - first(lo))
    return widths


def cropped_scene(scene: Path, res: int, box) -> Path:
    """A copy of `scene` (under OUT, with a <path> back to the scene's folder for its files) whose
    film renders only the window box = (x0, y0, w, h) of a res × res image."""
    import re

    text = scene.read_text()
    x0, y0, w, h = box
    crop = (f'<integer name="crop_offset_x" value="{x0}"/><integer name="crop_offset_y" value="{y0}"/>'
            f'<integer name="crop_width" value="{w}"/><integer name="crop_height" value="{h}"/>')
    text, n = re.subn(r'(<film type="hdrfilm"[^>]*>)', lambda m: m.group(1) + crop, text, count=1)
    if n != 1:
        raise SystemExit(f"{scene}: no <film type=\"hdrfilm\"> to crop")
    text = re.sub(r'(<scene[^>]*>)', lambda m: m.group(1) + f'<path value="{scene.resolve().parent}"/>', text, count=1)
    out = OUT / f"{scene.stem}_crop_{res}_{x0}_{y0}_{w}_{h}.xml"
    out.write_text(text)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=str(common.REPO_ROOT / "scenes" / "glass_ball_focus.xml"))
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--photons", type=int, default=250_000)
    ap.add_argument("--ref-factor", type=int, default=40)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--ref-k", type=int, default=30, help="reference A's k (its noise falls as 1/k, its blur as sqrt(k/N))")
    ap.add_argument("--ref-scale", type=float, default=4.0, help="reference B's differential_scale (noise as 1/scale^2, blur as scale/sqrt(N))")
    ap.add_argument("--ks", default="15,30,60,120,250")
    ap.add_argument("--scales", default="1,2,4,8,16")
    ap.add_argument("--knn-variants", default="",
                    help="also run every k with each of these parameter sets, separated by ';' (e.g. "
                         "'caustic_lookup_radius=0.1;kernel=cone,caustic_lookup_radius=0.1')")
    ap.add_argument("--diff-variants", default="",
                    help="also run every scale with each of these parameter sets, separated by ';' (e.g. "
                         "'differential_max_radius=0.1')")
    ap.add_argument("--edge-res", type=int, default=0,
                    help="also measure the edges at this resolution (a crop around the caustic, same photons)")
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
    rk, rs = args.ref_k, args.ref_scale
    ref_img, t = run(f"caustic_photons={n_ref},lookup_size={rk}", f"ref_{n_ref}" + (f"_k{rk}" if rk != 30 else ""))
    ref = ref_img - base
    common.log(f"reference A (k-NN): {n_ref} photons, k = {rk} ({t and f'{t:.1f} s'}); caustic mean {ref.mean():.5f}")
    ref_b_img, t = run(f"caustic_photons={n_ref},caustic_kernel=differential,differential_scale={rs:g}",
                       f"refd_{n_ref}" + (f"_s{rs:g}" if rs != 4 else ""))
    ref_b = ref_b_img - base
    common.log(f"reference B (differential, scale {rs:g}): {n_ref} photons ({t and f'{t:.1f} s'}); "
               f"caustic mean {ref_b.mean():.5f}; relMSE(A, B) {rel_mse(ref_b, ref):.3e}")
    rows = []
    n = args.photons
    edges_a, edges_b = edge_pixels(ref), edge_pixels(ref_b)
    # (label, integrator parameters, cache name) of every run at N photons.
    runs = []
    for k in [int(k) for k in args.ks.split(",")]:
        for v in [""] + [v for v in args.knn_variants.split(";") if v]:
            runs.append((f"k-NN, k = {k}" + (f", {v}" if v else ""),
                         f"caustic_photons={n},lookup_size={k}" + (f",{v}" if v else ""),
                         f"knn_{n}_{k}" + (f"_{variant_tag(v)}" if v else "")))
    for s in [float(s) for s in args.scales.split(",")]:
        for v in [""] + [v for v in args.diff_variants.split(";") if v]:
            runs.append((f"differential, scale {s:g}" + (f", {v}" if v else ""),
                         f"caustic_photons={n},caustic_kernel=differential,differential_scale={s}" + (f",{v}" if v else ""),
                         f"diff_{n}_{s}" + (f"_{variant_tag(v)}" if v else "")))
    for name, params, cname in runs:
        img, t = run(params, cname)
        c = img - base
        rows.append((name, rel_mse(c, ref), rel_mse(c, ref_b), edge_width(c, ref), c.mean() / ref.mean(), t,
                     rel_mse(c[edges_a], ref[edges_a]), rel_mse(c[edges_b], ref_b[edges_b]), edge_leak(c, ref),
                     params, cname))
    print(f"\n{Path(args.scene).name}, {args.res}², {args.spp} spp, {n} caustic photons, seed {args.seed}; "
          f"references: {n_ref} photons, A k-NN k = {rk} (edge width {edge_width(ref, ref):.2f} px), "
          f"B differential scale {rs:g} (edge width {edge_width(ref_b, ref):.2f} px)\n")
    print(f"edge pixels (the caustic's, where its reference jumps by > 30 % to a neighbour): "
          f"{int(edges_a.sum())} in A, {int(edges_b.sum())} in B; light within 2 pixels outside the edge "
          f"(edge_leak): A {100 * edge_leak(ref, ref):.2f} %, B {100 * edge_leak(ref_b, ref):.2f} %\n")
    print("| caustic estimate | relative MSE vs A | vs B | edge pixels' relative MSE vs A | vs B "
          "| light outside the edge | edge width 10–90 % (px) | mean / A | render s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, e, eb, w, m, t, ea, eab, leak, _, _ in rows:
        print(f"| {name} | {e:.3e} | {eb:.3e} | {ea:.3e} | {eab:.3e} | {100 * leak:.2f} % | {w:.2f} | {m:.4f} | "
              f"{t and f'{t:.1f}' or 'cached'} |")
    for col, label in ((1, "A"), (2, "B")):
        best_knn = min(r[col] for r in rows if r[0].startswith("k-NN"))
        best_diff = min(rows, key=lambda r: r[col] if r[0].startswith("diff") else float("inf"))
        ratio = best_diff[col] / best_knn
        print(f"reference {label}: best differential ({best_diff[0]}) / best k-NN relative MSE: {ratio:.3f} "
              f"({'meets' if ratio <= 0.5 else 'misses'} the ≤ 1/2 target)")
    if args.edge_res:
        edges(args, binary, tag, ref, rows, run_spec=(rk, n_ref))


def edges(args, binary, tag, ref, rows, run_spec) -> None:
    """The outer edges of the caustic at --edge-res, in a crop around it: the same photons (same
    seed and count) as the 256² runs, so the kernels' blur is seen beyond the pixel filter's."""
    import numpy as np

    rk, n_ref = run_spec
    lum = ref.mean(axis=2)
    ys, xs = np.nonzero(lum > 0.05 * lum.max())
    f = args.edge_res / args.res
    pad = 4
    x0, y0 = int((xs.min() - pad) * f), int((ys.min() - pad) * f)
    w, h = int((xs.max() - xs.min() + 1 + 2 * pad) * f), int((ys.max() - ys.min() + 1 + 2 * pad) * f)
    scene = cropped_scene(Path(args.scene), args.edge_res, (x0, y0, w, h))
    ctag = f"{tag}_edge{args.edge_res}"
    crun = lambda params, name: render(binary, scene, args.edge_res, args.spp, args.threads, args.seed, params,
                                       f"{ctag}_{name}")
    cbase, _ = crun("caustic_photons=0", "none")
    cref = crun(f"caustic_photons={n_ref},lookup_size={rk}", f"ref_{n_ref}_k{rk}")[0] - cbase
    cl = cref.mean(axis=2)
    # The rows that cross the caustic's bright part, each split at the reference row's centroid.
    rows_ = [y for y in range(cl.shape[0]) if cl[y].max() > 0.15 * cl.max()]
    cols = np.arange(cl.shape[1])
    splits = {y: int(round((cl[y] * cols).sum() / cl[y].sum())) for y in rows_}
    def width(img):
        l = img.mean(axis=2)
        return float(np.mean([w for y in rows_ for w in outer_edge_width(l[y], splits[y])]))
    best = {}
    for r in rows:
        kind = "k-NN" if r[0].startswith("k-NN") else "differential"
        if kind not in best or r[1] < best[kind][1]:
            best[kind] = r
    print(f"\nOuter edges at {args.edge_res}² (crop {w}×{h} at ({x0}, {y0}); each of the {len(rows_)} rows "
          f"through the caustic's bright part; 10–90 % rise of its left and right outer edges, averaged, in {args.edge_res}² pixels, and in {args.res}² pixels):\n")
    print(f"| estimate | edge width ({args.edge_res}² px) | ({args.res}² px) |")
    print("|---|---|---|")
    wr = width(cref)
    print(f"| reference A ({n_ref} photons, k = {rk}) | {wr:.2f} | {wr / f:.2f} |")
    rs = args.ref_scale
    crefb = crun(f"caustic_photons={n_ref},caustic_kernel=differential,differential_scale={rs:g}",
                 f"refd_{n_ref}_s{rs:g}")[0] - cbase
    wb = width(crefb)
    print(f"| reference B ({n_ref} photons, differential scale {rs:g}) | {wb:.2f} | {wb / f:.2f} |")
    for kind, r in best.items():
        name, params, cname = r[0], r[-2], r[-1]
        c = crun(params, cname)[0] - cbase
        wc = width(c)
        print(f"| {name} (best by relative MSE) | {wc:.2f} | {wc / f:.2f} |")


if __name__ == "__main__":
    main()
