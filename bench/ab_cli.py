#!/usr/bin/env python3
"""Same-run A/B throughput of two caustic CLI binaries (e.g. before and after a refactor).

Usage
-----
  python3 bench/ab_cli.py BEFORE_BINARY AFTER_BINARY [--repeat 5] [--threads 2]
                          [--cases default:path default:photonmapper vcm/cornell_point.xml:vcm ...]
                          [--cpu] [--json out.json]

Each case is SCENE:INTEGRATOR[:SPP] (SCENE `default` is the built-in scene; others are paths
under scenes/). The two binaries alternate (A, B, A, B, …) --repeat times per case, so both see
the same machine; each run is a whole process timed from outside (scene loading, preprocess,
rendering, writing a PFM into a temporary directory), by the wall clock or, with --cpu, by the
CPU seconds it used (on a shared virtual machine the wall clock varies by ±15-35 % from run to
run; CPU time much less). The table gives, per binary, the best
and the worst wall time, and the ratio of the best times (after / before: below 1 is faster).
The noise of the measurement is the spread of one binary's own runs, (worst − best) / best,
printed beside it: a ratio within that spread is no change.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

DEFAULT_CASES = [
    "default:path:16",
    "default:photonmapper:16",
    "default:vcm:16",
    "default:sppm:16",
    "vcm/cornell_point.xml:path:8",
    "vcm/cornell_point.xml:vcm:8",
    "vcm/cornell_point.xml:bdpt:8",
    "vcm/cornell_area.xml:vcm:8",
]


def run(binary: str, scene: str, integrator: str, spp: int, threads: int, out: Path, cpu: bool) -> float:
    cmd = [binary, "render"]
    if scene != "default":
        cmd.append(str(ROOT / "scenes" / scene))
    cmd += ["--integrator", integrator, "--threads", str(threads), "--quiet", "-o", str(out)]
    cmd += ["--passes", str(spp)] if integrator in ("ppm", "sppm", "pppm") else ["--spp", str(spp)]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds (user + system) of the process: what a virtual machine's stolen time and
    # other tenants do not add to, unlike the wall clock.
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime) if cpu else wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--cases", nargs="+", default=DEFAULT_CASES)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--cpu", action="store_true", help="time CPU seconds (user + system) instead of wall time")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "ab.pfm"
        for case in args.cases:
            parts = case.split(":")
            # vcm:ppm style names contain a colon: SCENE:NAME[:NAME2][:SPP]
            spp = int(parts[-1]) if parts[-1].isdigit() else 16
            name_parts = parts[1:-1] if parts[-1].isdigit() else parts[1:]
            scene, integrator = parts[0], ":".join(name_parts)
            times: dict[str, list[float]] = {"before": [], "after": []}
            for _ in range(args.repeat):
                for label, binary in (("before", args.before), ("after", args.after)):
                    times[label].append(run(binary, scene, integrator, spp, args.threads, out, args.cpu))
            b, a = times["before"], times["after"]
            noise = max((max(b) - min(b)) / min(b), (max(a) - min(a)) / min(a))
            ratio = min(a) / min(b)
            rows.append({"case": case, "before": b, "after": a, "ratio": ratio, "noise": noise})
            print(
                f"{case:32s} before {min(b):7.3f}-{max(b):7.3f} s  after {min(a):7.3f}-{max(a):7.3f} s  "
                f"after/before {ratio:5.3f}  (noise ±{100 * noise:4.1f} %)",
                flush=True,
            )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
