#!/usr/bin/env python3
"""Overhead of distributed rendering on a local Ray cluster against one process.

Renders the same passes of the default scene (a) in this process with `threads` threads and
(b) with caustic.distributed on a local Ray cluster of `threads` CPUs (one render thread per
task), and reports samples/s of each and their ratio. The distributed time runs from the
first submission to the last merge: it includes shipping the scene bundle, starting worker
processes (the "cold" run, first on a fresh cluster) or not (the "warm" run, workers alive),
loading the scene in every worker and returning every buffer; it excludes ray.init.

    .venv/bin/python bench/distributed_overhead.py [--passes 256] [--integrator path]

Needs the caustic package (tests/all.sh builds it into .venv) and ray.
"""

import argparse
import json
import time

import numpy as np
import ray

import caustic
import caustic.distributed as cd


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--passes", type=int, default=256)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--integrator", default=None, help="default: the scene's (path)")
    ap.add_argument("--res", type=int, default=None, help="default: the scene's (256)")
    ap.add_argument("--batch", type=int, default=None)
    ap.add_argument("-P", dest="param", action="append", default=[], metavar="NAME=VALUE")
    a = ap.parse_args()
    defaults = {"res": a.res} if a.res else {}
    params = {}
    for p in a.param:
        k, _, v = p.partition("=")
        params[k] = float(v) if "." in v else int(v)

    scene = caustic.load_default(**defaults)
    pixels = scene.width * scene.height
    t = time.monotonic()
    one = caustic.render_passes(scene, 0, a.passes, integrator=a.integrator, threads=a.threads, **params)
    single_s = time.monotonic() - t
    single_rate = a.passes * pixels / single_s

    t = time.monotonic()
    ray.init(num_cpus=a.threads, include_dashboard=False, log_to_driver=False)
    init_s = time.monotonic() - t
    runs = {}
    for label in ("cold", "warm"):
        res = cd.render(None, a.integrator, a.passes, batch_passes=a.batch, defaults=defaults, params=params,
                        threads_per_task=1)
        assert res.buffer.ranges == [(0, a.passes)], res.buffer.ranges
        diff = float(np.max(np.abs(res.buffer.data - one.data) / np.maximum(np.abs(one.data), 1e-12)))
        runs[label] = {"seconds": res.seconds, "samples_per_second": res.samples_per_second,
                       "ratio": res.samples_per_second / single_rate, "tasks": res.tasks_submitted,
                       "max_rel_diff_vs_single": diff}
    ray.shutdown()
    out = {"scene": "default", "integrator": one.integrator, "size": [scene.width, scene.height],
           "passes": a.passes, "threads": a.threads, "single_seconds": single_s,
           "single_samples_per_second": single_rate, "ray_init_seconds": init_s, "distributed": runs}
    print(json.dumps(out, indent=2))
    for label, r in runs.items():
        print(f"{label}: {r['samples_per_second'] / 1e6:.3f} M samples/s distributed vs "
              f"{single_rate / 1e6:.3f} single-process = {100 * r['ratio']:.1f} % ({r['tasks']} tasks, "
              f"{r['seconds']:.2f}s vs {single_s:.2f}s)")


if __name__ == "__main__":
    main()
