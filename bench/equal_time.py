#!/usr/bin/env python3
"""Equal-time comparison of caustic's estimators: each integrator renders each scene for the
same wall-clock budget (the whole process, timed from outside), and its error against a long
path-traced reference is printed as a Markdown table.

Usage
-----
  python3 bench/equal_time.py [--scenes A.xml B.xml ...] [--res 256] [--times 60]
      [--integrators path photonmapper] [--reference-spp 2048] [--threads 2] [--json out.json]
      [--plot out.png]

Metrics (issue 14, section 3), over every pixel (the light's own pixels included):
* relative MSE: the mean over pixels and channels of (x - ref)^2 / (ref^2 + 1e-2), as rendering
  papers report it, with the RMSE beside it;
* the worst 32x32 block's relative error of the mean, over blocks away from edges (pixels
  where the reference jumps by more than 30 % to a neighbour, dilated by two pixels, are left
  out; blocks with fewer than half their pixels left are skipped);
* spp reached and the budget actually used (wall time of the process / budget).

The reference of a scene is caustic's own path tracer, --reference-parts renders (default two)
of --reference-spp samples per pixel each with different seeds, averaged and cached under
target/equal_time/ (delete them to re-render; more parts add to the cached ones). Their spread
measures the reference's own noise: the relative MSE of the average of K parts against the
truth is about the mean pairwise relMSE(a, b) / (2 K), printed beside every table (and as the
last column, each error's multiple of it) so that it can be checked against the 10 % of the
smallest error it judges.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

# Seeds of the reference's parts, in order (`--reference-parts K` takes the first K).
REF_SEEDS = (1_000_003, 2_000_003, 3_000_017, 4_000_037, 5_000_011, 6_000_011, 7_000_003, 8_000_009)


def read_pfm(path: Path):
    import numpy as np

    data = path.read_bytes()
    header = []
    i = 0
    while len(header) < 4:
        while data[i:i + 1].isspace():
            i += 1
        j = i
        while not data[j:j + 1].isspace():
            j += 1
        header.append(data[i:j].decode())
        i = j
    i += 1
    w, h, scale = int(header[1]), int(header[2]), float(header[3])
    ch = 3 if header[0] == "PF" else 1
    arr = np.frombuffer(data[i:i + w * h * ch * 4], dtype="<f4" if scale < 0 else ">f4").reshape(h, w, ch)
    return arr[::-1].astype(np.float64)


def rel_mse(img, ref) -> float:
    return float((((img - ref) ** 2) / (ref ** 2 + 1e-2)).mean())


def rmse(img, ref) -> float:
    return float(((img - ref) ** 2).mean() ** 0.5)


def edge_mask(lum):
    """Pixels where the luminance image `lum` jumps by more than 30 % to a 4-neighbour (both
    pixels of each such pair; +0.05 in the denominator keeps dark noise out)."""
    import numpy as np

    edge = np.zeros(lum.shape, bool)
    for axis in (0, 1):
        a, b = lum, np.roll(lum, 1, axis)
        jump = np.abs(a - b) / (np.minimum(a, b) + 0.05) > 0.3
        edge |= jump | np.roll(jump, -1, axis)
    return edge


def dilate(mask, k: int):
    """`mask` grown by k 4-connected pixel rings."""
    import numpy as np

    for _ in range(k):
        mask = mask | np.roll(mask, 1, 0) | np.roll(mask, -1, 0) | np.roll(mask, 1, 1) | np.roll(mask, -1, 1)
    return mask


def block_errors(img, ref, block: int = 32):
    """Relative error of the mean of each block away from edges (module documentation)."""
    lum = ref.mean(2)
    keep = ~dilate(edge_mask(lum), 2)
    h, w = lum.shape
    errs = []
    for y in range(0, h, block):
        for x in range(0, w, block):
            k = keep[y:y + block, x:x + block]
            if k.mean() < 0.5:
                continue
            m = img[y:y + block, x:x + block][k].mean()
            r = ref[y:y + block, x:x + block][k].mean()
            errs.append(abs(m - r) / max(r, 1e-9))
    return errs


def run_spp(binary, scene, res, spp, seed, out, threads):
    """A path-traced reference half of `spp` samples per pixel (a sample count, not a time, so
    that other work on the machine slows it down without making it noisier)."""
    import subprocess

    cmd = [str(binary), "render", str(scene), "-D", f"res={res}", "--spp", str(spp), "--integrator", "path",
           "--seed", str(seed), "--quiet", "-o", str(out)]
    if threads:
        cmd += ["--threads", str(threads)]
    subprocess.run(cmd, check=True)


def run(binary, scene, res, seconds, integrator, seed, out, threads):
    r = common.render_caustic(binary, scene, res, seconds, integrator, seed, out, threads)
    sys.stderr.write(r.stderr)
    r.check()
    return r.wall_s, r.spp


def main() -> int:
    common.ensure_venv_and_reexec(__file__)
    common.ensure_packages({"numpy": "numpy"})
    import numpy as np

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="+", default=["scenes/cornell_caustic.xml"])
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--times", type=float, nargs="+", default=[60.0])
    ap.add_argument("--integrators", nargs="+", default=["path", "photonmapper"])
    ap.add_argument("--reference-spp", type=int, default=2048, help="samples per pixel of each part of the reference")
    ap.add_argument("--reference-parts", type=int, default=2, help=f"renders averaged into the reference (2 to {len(REF_SEEDS)})")
    ap.add_argument("--references-only", action="store_true")
    ap.add_argument("--threads", type=int)
    ap.add_argument("--json")
    ap.add_argument("--plot", help="PNG of relative MSE against wall time (first scene)")
    ap.add_argument("--caustic")
    args = ap.parse_args()

    binary = common.ensure_caustic_binary(args.caustic)
    if binary is None:
        raise SystemExit("caustic binary not found")
    if not 2 <= args.reference_parts <= len(REF_SEEDS):
        raise SystemExit(f"--reference-parts must lie in [2, {len(REF_SEEDS)}]")
    work = common.REPO_ROOT / "target" / "equal_time"
    work.mkdir(parents=True, exist_ok=True)
    rows = []
    tables = []
    for scene in args.scenes:
        name = Path(scene).stem
        halves = []
        for k, seed in enumerate(REF_SEEDS[:args.reference_parts]):
            p = work / f"{name}_{args.res}_ref{k}_{args.reference_spp}.pfm"
            if not p.exists():
                common.log(f"{name}: path-traced reference half {k}, {args.reference_spp} spp -> {common.rel(p)}")
                run_spp(binary, scene, args.res, args.reference_spp, seed, p, args.threads)
            halves.append(read_pfm(p))
        parts = len(halves)
        ref = sum(halves) / parts
        pairs = [rel_mse(a, b) for i, a in enumerate(halves) for b in halves[i + 1:]]
        ref_noise = sum(pairs) / len(pairs) / (2.0 * parts)
        if args.references_only:
            common.log(f"{name}: reference relMSE noise about {ref_noise:.3e}")
            continue
        scene_rows = []
        for seconds in args.times:
            for integ in args.integrators:
                out = work / f"{name}_{args.res}_{integ}_{int(seconds)}.pfm"
                wall, spp = run(binary, scene, args.res, seconds, integ, 7, out, args.threads)
                img = read_pfm(out)
                if img.shape != ref.shape:
                    raise SystemExit(f"{out}: shape {img.shape} differs from the reference {ref.shape}")
                blocks = block_errors(img, ref)
                row = {"scene": name, "integrator": integ, "budget_s": seconds, "wall_s": round(wall, 2),
                       "budget_used": round(wall / seconds, 3), "spp": spp, "rel_mse": rel_mse(img, ref),
                       "rmse": rmse(img, ref), "worst_block_mean_err": max(blocks) if blocks else None,
                       "blocks": len(blocks), "reference_rel_mse_noise": ref_noise}
                rows.append(row)
                scene_rows.append(row)
                common.log(f"{name} {integ:>14} budget {seconds:.0f}s wall {wall:.1f}s {spp} spp "
                           f"relMSE {row['rel_mse']:.3e} RMSE {row['rmse']:.4f}")
        lines = [f"{name} ({args.res}x{args.res}); reference noise relMSE ~{ref_noise:.2e}",
                 "| budget | integrator | spp | wall (budget used) | relative MSE | RMSE | worst 32x32 block mean |"
                 " relMSE / path | relMSE / reference noise |",
                 "|---|---|---|---|---|---|---|---|---|"]
        for seconds in args.times:
            r = [x for x in scene_rows if x["budget_s"] == seconds]
            base = next((x for x in r if x["integrator"] == "path"), r[0])
            for x in r:
                wb = f"{100 * x['worst_block_mean_err']:.2f} % ({x['blocks']})" if x["blocks"] else "-"
                lines.append(f"| {seconds:.0f} s | {x['integrator']} | {x['spp']} | {x['wall_s']:.1f} s "
                             f"({100 * x['budget_used']:.1f} %) | {x['rel_mse']:.3e} | {x['rmse']:.4f} | {wb} | "
                             f"{x['rel_mse'] / base['rel_mse']:.3f} | {x['rel_mse'] / ref_noise:.1f} |")
        tables.append("\n".join(lines))
    print("\n\n".join(tables))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    if args.plot and rows:
        common.ensure_packages({"matplotlib": "matplotlib"})
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        first = rows[0]["scene"]
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for integ in args.integrators:
            r = [x for x in rows if x["integrator"] == integ and x["scene"] == first]
            ax.loglog([x["wall_s"] for x in r], [x["rel_mse"] for x in r], "o-", label=integ)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("relative MSE vs reference")
        ax.set_title(f"{first}, {args.res}x{args.res}")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)
        common.log(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
