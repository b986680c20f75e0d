#!/usr/bin/env python3
"""Interleaved volpath throughput: Mitsuba 3 scalar_rgb against one or more caustic binaries.

For a shared, loaded machine: the sides run alternately (Mitsuba, then each caustic binary, then
Mitsuba again, ...) for --repeat rounds, and the median of each side is reported with the load
average before and after, so that a load spike hits every side alike. Mitsuba's time excludes
scene loading (as `mitsuba_compare.py bench`); caustic's is its whole process.

  bench/.venv/bin/python bench/media_ab.py scenes/reference/media_glass_hg.xml \
      --caustic base=/tmp/caustic-old --caustic new=$CARGO_TARGET_DIR/release/caustic \
      --spp 64 -D res=128 --threads 2 --repeat 5
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mitsuba_compare as mc  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenes", nargs="+")
    p.add_argument("--caustic", action="append", required=True, metavar="NAME=PATH")
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("-D", "--define", action="append", metavar="NAME=VALUE")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--variant", default=mc.SCALAR_VARIANT)
    args = p.parse_args()
    binaries = [tuple(c.split("=", 1)) for c in args.caustic]
    mi = mc.import_mitsuba(args.variant, args.threads)
    defines = mc._parse_defines(args.define)
    for scene in args.scenes:
        src = Path(scene).resolve()
        load0 = os.getloadavg()[0]
        times: dict[str, list[float]] = {"mitsuba": []}
        with mc.prepared_scene(src, box=False, width=None, height=None, spp=args.spp, max_depth=None,
                               defines=defines) as xml, \
                tempfile.TemporaryDirectory(prefix="caustic-ab-") as work:
            r = mc.MitsubaRenderer(mi, xml)
            r.warmup(args.spp)
            n = r.width * r.height * args.spp
            for k in range(args.repeat):
                times["mitsuba"].append(r.render(args.spp, seed=k)[1])
                for name, path in binaries:
                    _, dt, _ = mc.render_caustic(mi, Path(path), xml, args.spp, k, Path(work), args.threads)
                    times.setdefault(name, []).append(dt)
        load1 = os.getloadavg()[0]
        m = statistics.median(times["mitsuba"])
        print(f"{src.stem}  {r.width}x{r.height}  spp {args.spp}  median of {args.repeat}  threads "
              f"{args.threads}  load average {load0:.1f} -> {load1:.1f}")
        for name, ts in times.items():
            med = statistics.median(ts)
            print(f"  {name:<10} {med:7.3f} s  {n / med / 1e6:7.3f} M samples/s  x{m / med:5.2f} {args.variant}"
                  f"   [{' '.join(f'{t:.2f}' for t in ts)}]")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
