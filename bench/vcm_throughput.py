#!/usr/bin/env python3
"""Throughput of caustic's estimators on the SmallVCM Cornell box, against the published
SmallVCM code's numbers on this machine (from the tracker: 512², 2 cores, samples counted as
pixels × iterations).

Usage
-----
  python3 bench/vcm_throughput.py [--res 512] [--threads 2] [--seconds 20] [--repeat 3] [--json out.json]

Each integrator renders scenes/vcm/cornell_point.xml (variant B: point light, glossy floor)
for about --seconds (whole iterations; the time is caustic's own render time, scene loading
excluded, as SmallVCM's timer excludes it too), and vcm also renders
scenes/vcm/cornell_area.xml (variant A: the area light box). Both scenes set max_depth 10
and rr_depth 1 (SmallVCM's path length and its Russian roulette from the first bounce), which
caustic's --integrator keeps. The table prints M samples/s and the ratio to SmallVCM.

Each configuration runs --repeat times in a row and the table gives the best rate (the usual
minimum-time rule: on a shared machine other load only ever slows a run down) with the
slowest beside it, so the spread the machine added is visible.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

# Million samples per second measured with the SmallVCM code on this machine (512², 2 cores),
# as given in the tracker issue.
SMALLVCM = {
    ("B", "path"): 1.23,
    ("B", "lighttracer"): 1.75,
    ("B", "vcm:ppm"): 1.06,
    ("B", "bpm"): 0.48,
    ("B", "bdpt"): 0.51,
    ("B", "vcm"): 0.27,
    ("A", "vcm"): 0.24,
}
SCENES = {"A": "scenes/vcm/cornell_area.xml", "B": "scenes/vcm/cornell_point.xml"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", type=int, default=512)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3, help="runs per configuration (best reported)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()

    binary = common.ensure_caustic_binary(None)
    if binary is None:
        print("no caustic binary (cargo build --release failed)", file=sys.stderr)
        return 1
    out_dir = common.REPO_ROOT / "target" / "vcm_throughput"
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    print(f"{'scene':5} {'integrator':12} {'iterations':>10} {'seconds':>8} {'M samples/s':>12} "
          f"{'slowest':>8} {'SmallVCM':>9} {'ratio':>6}")
    for (variant, integrator), peer in SMALLVCM.items():
        scene = common.REPO_ROOT / SCENES[variant]
        out = out_dir / f"{variant}_{integrator.replace(':', '_')}.pfm"
        finals = []
        for _ in range(max(1, args.repeat)):
            r = common.render_caustic(binary, str(scene), args.res, args.seconds, integrator, 1, out, args.threads)
            if r.returncode != 0 or r.final is None:
                print(r.stderr, file=sys.stderr)
                return 1
            finals.append(r.final)
        final = max(finals, key=lambda f: f["msamples_per_s"])
        rate = final["msamples_per_s"]
        slowest = min(f["msamples_per_s"] for f in finals)
        ratio = rate / peer
        rows.append({"scene": variant, "integrator": integrator, "iterations": final["spp"],
                     "seconds": final["elapsed_s"], "msamples_per_s": rate, "slowest_msamples_per_s": slowest,
                     "runs": len(finals), "smallvcm": peer, "ratio": ratio})
        print(f"{variant:5} {integrator:12} {final['spp']:>10} {final['elapsed_s']:>8.2f} {rate:>12.3f} "
              f"{slowest:>8.3f} {peer:>9.2f} {ratio:>5.2f}x")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
