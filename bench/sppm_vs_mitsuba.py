#!/usr/bin/env python3
"""Equal time, caustic's progressive integrators against Mitsuba 3's `path` (issue 18).

Usage
-----
  python3 bench/sppm_vs_mitsuba.py --scene scenes/glass_ball_focus.xml [--res 256] [--time 60]
      [--ref-spp 4096] [--threads 2] [--run LABEL:INTEGRATOR[:KEY=VALUE,...]] ... [--json out.json]

Run with a Python that has mitsuba and numpy (e.g. `/work/main/bench/.venv/bin/python`) and
DRJIT_LIBLLVM_PATH pointing at a libLLVM >= 16 (see /work/shared/PEERS.md).

* Reference: Mitsuba 3 `path` (llvm_ad_rgb), two parts of --ref-spp and --ref-spp-b samples
  per pixel with different seeds, averaged by spp and cached under target/sppm_mitsuba/;
  relMSE(a, b)/((na + nb)(1/na + 1/nb)) estimates the reference's own relative MSE (printed).
* Peer: Mitsuba 3 `path` (llvm_ad_rgb) for --time seconds of rendering after a JIT warm-up
  (the warm-up is not counted, in Mitsuba's favour): batches of spp with fresh seeds until the
  budget is spent, averaged.
* caustic: each --run is `caustic render --time T --integrator I -P k=v ...` (whole process
  timed from outside).
* Every image is kept under target/sppm_mitsuba/ (caustic's as LABEL.pfm, Mitsuba's as
  mitsuba_<time>s.npy); `--score LABEL=FILE ...` judges them again against a longer reference
  without rendering.

Metrics: relative MSE (mean over pixels and channels of (x - ref)^2 / (ref^2 + 1e-2), as
bench/equal_time.py), the ratio to Mitsuba's, RMSE, the image mean ratio, and the share of each run's
squared relative error in the two 32x32 blocks where it is largest (the caustic's blocks on
glass_ball_focus) with those blocks named.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
from equal_time import read_pfm, rel_mse  # noqa: E402

REF_SEEDS = (7_000_001, 8_000_001)


def mitsuba(threads: int):
    import drjit as dr
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    mi.set_log_level(mi.LogLevel.Warn)
    dr.set_thread_count(threads)
    return mi


def render_mitsuba(mi, scene, spp: int, seed: int, batch: int = 64):
    import numpy as np

    acc, done = None, 0
    while done < spp:
        n = min(batch, spp - done)
        img = np.array(mi.render(scene, spp=n, seed=seed + done))[..., :3].astype(np.float64) * n
        acc = img if acc is None else acc + img
        done += n
    return acc / spp


def render_mitsuba_for(mi, scene, seconds: float, batch: int, seed: int):
    import numpy as np

    acc, spp = None, 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        img = np.array(mi.render(scene, spp=batch, seed=seed + spp))[..., :3].astype(np.float64)
        acc = img * batch if acc is None else acc + img * batch
        spp += batch
    return acc / spp, spp, time.perf_counter() - t0


def block_shares(img, ref, block: int = 32):
    """(share of the squared relative error per block, (row, col)) sorted, largest first."""
    err = (((img - ref) ** 2) / (ref ** 2 + 1e-2)).sum(2)
    h, w = err.shape
    total = err.sum()
    out = []
    for by in range(0, h, block):
        for bx in range(0, w, block):
            out.append((float(err[by:by + block, bx:bx + block].sum() / total), (by // block, bx // block)))
    return sorted(out, reverse=True)


def block_rel_mse(img, ref, block: int = 32):
    """Relative MSE of every block × block tile (rows, columns)."""
    err = (((img - ref) ** 2) / (ref ** 2 + 1e-2)).mean(2)
    h, w = err.shape
    return err[: h - h % block, : w - w % block].reshape(h // block, block, w // block, block).mean(axis=(1, 3))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", required=True)
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--time", type=float, default=60.0)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--ref-spp-b", type=int, help="spp of the reference's second part (default --ref-spp)")
    ap.add_argument("--ref-pfm", nargs=2, help="two reference parts as PFM (e.g. bench/equal_time.py's "
                    "cached path-traced halves) instead of Mitsuba's; --ref-spp/--ref-spp-b give their spp")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--mitsuba-batch", type=int, default=16)
    ap.add_argument("--run", action="append", default=[], help="LABEL:INTEGRATOR[:k=v,k=v]")
    ap.add_argument("--no-mitsuba", action="store_true", help="skip the Mitsuba equal-time render")
    ap.add_argument("--references-only", action="store_true")
    ap.add_argument("--caustic")
    ap.add_argument("--binary-for", action="append", default=[], metavar="LABEL=PATH",
                    help="run LABEL with another caustic binary (e.g. a build of the previous commit, to "
                         "compare both in one run)")
    ap.add_argument("--score", action="append", default=[], metavar="LABEL=FILE",
                    help="score an image written by an earlier run (a caustic .pfm or the Mitsuba .npy this "
                         "script keeps) against the reference, rendering nothing: the same run's images "
                         "judged again by a quieter reference")
    ap.add_argument("--json")
    ap.add_argument("--blocks-against", metavar="LABEL",
                    help="also compare every run's 32x32-block relative MSE with this run's (issue 18: no block "
                         "worse by more than 10 %%): the worst block ratio, and how many blocks are worse by > 10 %%")
    args = ap.parse_args()
    import numpy as np

    work = common.REPO_ROOT / "target" / "sppm_mitsuba"
    work.mkdir(parents=True, exist_ok=True)
    name = Path(args.scene).stem
    mi = mitsuba(args.threads)
    scene = mi.load_file(str(args.scene), res=args.res)
    halves = []
    counts = (args.ref_spp, args.ref_spp_b or args.ref_spp)
    for k, (seed, spp) in enumerate(zip(REF_SEEDS, counts)):
        p = work / f"{name}_{args.res}_mref{k}_{spp}.npy"
        if args.ref_pfm:
            halves.append(read_pfm(Path(args.ref_pfm[k])))
            continue
        if not p.exists():
            common.log(f"{name}: Mitsuba reference part {k}, {spp} spp -> {common.rel(p)}")
            t0 = time.perf_counter()
            np.save(p, render_mitsuba(mi, scene, spp, seed))
            common.log(f"  {time.perf_counter() - t0:.0f} s")
        halves.append(np.load(p))
    # The spp-weighted mean; its relative MSE is relMSE(a, b) / ((na + nb)(1/na + 1/nb)).
    na, nb = counts
    ref = (na * halves[0] + nb * halves[1]) / (na + nb)
    ref_noise = rel_mse(halves[0], halves[1]) / ((na + nb) * (1 / na + 1 / nb))
    common.log(f"{name}: reference noise relMSE ~{ref_noise:.3e}, mean {ref.mean():.5f}")
    if args.references_only:
        return 0
    rows = []
    load0 = os.getloadavg()[0]
    for kv in args.score:
        label, f = kv.split("=", 1)
        img = np.load(f) if f.endswith(".npy") else read_pfm(Path(f))
        rows.append({"label": label, "spp": None, "wall_s": float("nan"), "img": img})
    if not args.no_mitsuba and not args.score:
        mi.render(scene, spp=args.mitsuba_batch, seed=1)  # JIT warm-up, not timed
        img, spp, wall = render_mitsuba_for(mi, scene, args.time, args.mitsuba_batch, 11)
        rows.append({"label": "mitsuba path (llvm_ad_rgb)", "spp": spp, "wall_s": wall, "img": img})
        # Kept, so that a quieter reference can judge this run again (--score).
        np.save(work / f"{name}_{args.res}_mitsuba_{args.time:.0f}s.npy", img)
    binary = common.ensure_caustic_binary(args.caustic)
    binaries = dict(kv.split("=", 1) for kv in args.binary_for)
    for spec in [] if args.score else args.run:
        parts = spec.split(":")
        label, integ = parts[0], parts[1]
        params = parts[2].split(",") if len(parts) > 2 and parts[2] else []
        out = work / f"{name}_{args.res}_{label}.pfm"
        cmd = [str(binaries.get(label, binary)), "render", args.scene, "-D", f"res={args.res}", "--time", str(args.time),
               "--integrator", integ, "--seed", "7", "--quiet", "-o", str(out), "--threads", str(args.threads)]
        for kv in params:
            cmd += ["-P", kv]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, stderr=subprocess.PIPE, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
        final = common.parse_final_line(proc.stderr) or {}
        rows.append({"label": label, "spp": final.get("passes") or final.get("spp"), "wall_s": wall,
                     "img": read_pfm(out)})
    load1 = os.getloadavg()[0]
    base = None
    print(f"{name} {args.res}x{args.res}, {args.time:.0f} s, {args.threads} threads, load {load0:.1f} -> {load1:.1f}; "
          f"reference noise relMSE {ref_noise:.2e}")
    print("| run | spp/passes | wall | relative MSE | / Mitsuba | corrected | RMSE | mean / ref | top-2 32x32 blocks' "
          "share of the error |")
    print("|---|---|---|---|---|---|---|---|---|")
    out_rows = []
    for r in rows:
        e = rel_mse(r["img"], ref)
        if base is None:
            base = e
        shares = block_shares(r["img"], ref)
        top = f"{100 * (shares[0][0] + shares[1][0]):.0f} % {shares[0][1]} {shares[1][1]}"
        mean_ratio = float(r["img"].mean() / ref.mean())
        rmse = float(np.sqrt(((r["img"] - ref) ** 2).mean()))
        # "corrected": the reference's own noise taken out of both errors.
        corrected = (e - ref_noise) / (base - ref_noise) if base > ref_noise else float("nan")
        print(f"| {r['label']} | {r['spp']} | {r['wall_s']:.1f} s | {e:.3e} | {e / base:.3f} | {corrected:.3f} | "
              f"{rmse:.4f} | {mean_ratio:.4f} | {top} |")
        out_rows.append({"label": r["label"], "spp": r["spp"], "wall_s": r["wall_s"], "rel_mse": e, "rmse": rmse,
                         "ratio": e / base, "mean_ratio": mean_ratio, "top_blocks": shares[:4]})
    if args.blocks_against:
        base_row = next((r for r in rows if r["label"] == args.blocks_against), None)
        if base_row is None:
            raise SystemExit(f"--blocks-against: no run labelled {args.blocks_against!r}")
        b0 = block_rel_mse(base_row["img"], ref)
        # The reference's own noise per block (relMSE of the two parts, scaled as ref_noise).
        noise = block_rel_mse(halves[0], halves[1]) / ((na + nb) * (1 / na + 1 / nb))
        print(f"\n32x32 blocks against '{args.blocks_against}' (ratio of block relative MSE; 'corrected' takes "
              f"the reference's per-block noise out of both)")
        print("| run | worst block ratio (block) | blocks worse by > 10 % | worst corrected ratio | corrected > 10 % |")
        print("|---|---|---|---|---|")
        for r in rows:
            if r is base_row:
                continue
            b = block_rel_mse(r["img"], ref)
            ratio = b / np.maximum(b0, 1e-30)
            corr = np.maximum(b - noise, 0) / np.maximum(b0 - noise, 1e-30)
            i = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            j = np.unravel_index(int(np.argmax(corr)), corr.shape)
            print(f"| {r['label']} | {ratio[i]:.3f} {tuple(int(v) for v in i)} | {int((ratio > 1.1).sum())} of {ratio.size} | "
                  f"{corr[j]:.3f} {tuple(int(v) for v in j)} | {int((corr > 1.1).sum())} |")
    if args.json:
        Path(args.json).write_text(json.dumps({"scene": name, "load": [load0, load1], "ref_noise": ref_noise,
                                               "rows": out_rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
