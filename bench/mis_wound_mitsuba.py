#!/usr/bin/env python3
"""Issue 14 §2: the water scenes of `crates/caustic/tests/mis_wound.rs`, wound with the vertex
normals and against them, rendered by Mitsuba 3 and by caustic; prints each image mean and
the ratios. Run the test first (it writes the scenes to target/mis-wound/), build the CLI
(`cargo build --release -p caustic-cli`), then, with a Python that has mitsuba 3 installed:

    python bench/mis_wound_mitsuba.py [--spp 256] [--res 64] [--cases dielectric,...] [--seed 0]
"""

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import mitsuba as mi
import numpy as np

REPO = Path(__file__).resolve().parent.parent


def mean(img) -> float:
    return float(np.asarray(img)[..., :3].mean())


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--res", type=int, default=64)
    ap.add_argument("--cases", default="dielectric,roughdielectric,conductor,diffuse,emitter")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--caustic", default=str(REPO / "target/release/caustic"))
    args = ap.parse_args()
    mi.set_variant("scalar_rgb")
    tmp = Path(tempfile.mkdtemp())
    rows = []
    for case in args.cases.split(","):
        means = {}
        for winding in ("wound", "miswound"):
            xml = REPO / "target/mis-wound" / f"{case}.{winding}.xml"
            scene = mi.load_file(str(xml), res=str(args.res))
            m = mean(mi.render(scene, spp=args.spp, seed=args.seed))
            out = tmp / f"{case}.{winding}.exr"
            subprocess.run(
                [args.caustic, "render", str(xml), "--spp", str(args.spp), "-o", str(out), "-D", f"res={args.res}", "--seed", str(args.seed)],
                check=True,
                capture_output=True,
            )
            c = mean(mi.Bitmap(str(out)))
            means[winding] = (m, c)
            print(f"{case} {winding}: mitsuba {m:.5f}, caustic {c:.5f}, caustic/mitsuba {c / m:.4f}", flush=True)
        rows.append((case, means))
    print("case: mitsuba mis-wound/wound, caustic mis-wound/wound")
    for case, m in rows:
        print(f"{case}: {m['miswound'][0] / m['wound'][0]:.4f}, {m['miswound'][1] / m['wound'][1]:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
