#!/usr/bin/env python3
"""Equal-time comparison of caustic's estimators on one scene (default: the built-in caustic
Cornell box): each integrator renders for the same wall-clock budget, and its RMSE against a
long path-traced reference is printed (and plotted against time with --plot).

Usage
-----
  python3 bench/equal_time.py [--scene SCENE.xml] [--res 128] [--times 30 60 120]
      [--integrators path photonmapper] [--reference REF.pfm | --reference-time 1800]
      [--threads 2] [--json out.json] [--plot docs/gallery/equal_time.png]

Each run's samples per pixel (as caustic reports them) are printed beside its RMSE and stored in
--json. The reference is rendered once by caustic's own path tracer for --reference-time seconds and
cached under target/equal_time/ (delete it to re-render); pass --reference to use another
image of the same size (PFM). Pixels that see the light directly (reference value > 1.5) are
left out of the RMSE: their error is pixel-coverage noise of the light's edge, the same for
every estimator. Each run's time is the whole process (scene load, photon tracing, the
irradiance-cache prepass, rendering), measured from outside; caustic's --time budget covers the
same (the preprocess stops when it runs out and rendering gets the rest), which the table shows.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402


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


def run_caustic(binary: Path, scene: str | None, res: int, seconds: float, integrator: str, seed: int,
                out: Path, threads: int | None) -> tuple[float, int | None]:
    """Renders for `seconds`; returns the wall time and the samples per pixel caustic reports
    (passes for the progressive integrators). Raises CalledProcessError when caustic fails."""
    r = common.render_caustic(binary, scene, res, seconds, integrator, seed, out, threads)
    sys.stderr.write(r.stderr)
    r.check()
    return r.wall_s, r.spp


def main() -> int:
    common.ensure_venv_and_reexec(__file__)
    common.ensure_packages({"numpy": "numpy"})
    import numpy as np

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", help="Mitsuba XML scene (default: caustic's built-in scene)")
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--times", type=float, nargs="+", default=[30.0, 60.0])
    ap.add_argument("--integrators", nargs="+", default=["path", "photonmapper"])
    ap.add_argument("--reference", type=Path)
    ap.add_argument("--reference-time", type=float, default=1800.0)
    ap.add_argument("--threads", type=int)
    ap.add_argument("--json")
    ap.add_argument("--plot")
    ap.add_argument("--caustic")
    args = ap.parse_args()

    binary = common.ensure_caustic_binary(args.caustic)
    if binary is None:
        raise SystemExit("caustic binary not found")
    work = common.REPO_ROOT / "target" / "equal_time"
    work.mkdir(parents=True, exist_ok=True)
    name = Path(args.scene).stem if args.scene else "cornell_caustic"
    ref_path = args.reference or work / f"{name}_{args.res}_ref.pfm"
    if not ref_path.exists():
        common.log(f"rendering the path-traced reference for {args.reference_time:.0f} s -> {common.rel(ref_path)}")
        run_caustic(binary, args.scene, args.res, args.reference_time, "path", 1_000_003, ref_path, args.threads)
    ref = read_pfm(ref_path)
    mask = ref.mean(2) < 1.5

    rows = []
    for seconds in args.times:
        for integ in args.integrators:
            out = work / f"{name}_{args.res}_{integ}_{int(seconds)}.pfm"
            wall, spp = run_caustic(binary, args.scene, args.res, seconds, integ, 7, out, args.threads)
            img = read_pfm(out)
            if img.shape != ref.shape:
                raise SystemExit(f"{out}: shape {img.shape} differs from the reference {ref.shape}")
            d = (img - ref)[mask]
            rmse = float(np.sqrt((d ** 2).mean()))
            rel = float(np.abs(img.mean() - ref.mean()) / ref.mean())
            rows.append({"integrator": integ, "budget_s": seconds, "wall_s": round(wall, 2), "spp": spp,
                         "rmse": rmse, "mean_rel_err": rel})
            common.log(f"{integ:>14} budget {seconds:6.0f}s wall {wall:7.1f}s {spp} spp RMSE {rmse:.5f}")

    print(f"\nequal time on {name} ({args.res}x{args.res}), RMSE against a {common.rel(ref_path)} reference")
    print(f"{'budget':>8} " + " ".join(f"{i:>30}" for i in args.integrators) + "   ratio (first/others)")
    for seconds in args.times:
        r = [x for x in rows if x["budget_s"] == seconds]
        cells = " ".join(f"{x['rmse']:>12.5f} ({x['wall_s']:4.0f}s, {x['spp'] or 0:>6} spp)" for x in r)
        ratios = " ".join(f"{r[0]['rmse'] / x['rmse']:.2f}" for x in r[1:])
        print(f"{seconds:>7.0f}s {cells}   {ratios}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    if args.plot:
        common.ensure_packages({"matplotlib": "matplotlib"})
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 3.5))
        for integ in args.integrators:
            r = [x for x in rows if x["integrator"] == integ]
            ax.loglog([x["wall_s"] for x in r], [x["rmse"] for x in r], "o-", label=integ)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("RMSE vs reference")
        ax.set_title(f"{name}, {args.res}x{args.res}")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)
        common.log(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
