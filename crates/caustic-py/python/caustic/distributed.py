"""Distributed rendering on Ray: batches of independent passes as Ray tasks.

    import caustic.distributed as cd
    res = cd.render("scenes/cornell_caustic.xml", integrator="pppm", passes=256,
                    defaults={"res": 512}, params={"photons_per_pass": 200_000},
                    time=600, output=["out.exr", "out.png"])
    res.image        # float32 (H, W, 3), the merge of every completed batch

How it works (docs/distributed.md has the scaling calculation):

* The driver loads the scene once (to check it and learn the files it reads), packs the scene
  file and every file it reads into one ``{relative path: bytes}`` bundle and puts it in Ray's
  object store: workers need no shared filesystem. A worker unpacks a bundle into a private
  temporary directory once and keeps the loaded scene for later batches of the same render.
* The passes ``0 .. passes`` are cut into batches of ``batch_passes`` (default passes / (4 x
  task slots), a slot being ``threads_per_task`` CPUs); each batch is one task
  that returns a :class:`caustic.PassBuffer` (its bytes) holding exactly its passes. Passes
  are keyed on (seed, global pass index), so a batch gives the same buffer wherever it runs.
* The driver merges buffers as they arrive, keyed by batch: a batch is merged once, only when
  its buffer holds all of its passes (``PassBuffer.merge`` also refuses overlapping passes).
  A failed task (an exception, a worker process that died, a lost node) is resubmitted, up to
  ``max_attempts`` attempts per batch; the render fails only when a batch runs out of them.
* At most ``max_in_flight`` tasks are outstanding, so driver memory is bounded by that many
  buffers plus the accumulator. Progressive output is written every ``output_every`` seconds
  and at the end. Under a time budget the driver stops submitting and returns the merge of
  the completed batches; tasks still running finish on the cluster, their results dropped
  (cancelling them can crash Ray 2.40's driver, see the end of ``render``).

Fault injection for tests: ``fail_first_attempt={batch_index: "raise" | "exit"}`` makes the
first attempt of those batches raise an exception or kill its worker process (``os._exit``).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import math
import os
import sys
import tempfile
import time as _time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

import caustic

__all__ = ["DistributedResult", "bundle_scene", "render", "main"]


@dataclasses.dataclass
class DistributedResult:
    """What a distributed render produced."""

    image: np.ndarray
    buffer: caustic.PassBuffer
    #: Passes merged (== buffer.passes).
    passes: int
    #: Wall-clock seconds from the first submission to the end of the loop (the last merge, or
    #: the time budget / Ctrl-C), without the tasks left in flight; excludes ray.init.
    seconds: float
    #: Samples (pixels x passes) per second over `seconds`.
    samples_per_second: float
    #: Tasks submitted, including retries.
    tasks_submitted: int
    #: Attempts that failed and were retried: (batch index, attempt, error text).
    failures: List[Tuple[int, int, str]]
    #: True when the time budget ended the render before all passes were merged.
    interrupted: bool


def _common_root(paths: Sequence[str]) -> str:
    dirs = [os.path.dirname(os.path.abspath(p)) for p in paths]
    return os.path.commonpath(dirs) if dirs else os.getcwd()


def bundle_scene(scene_path: Optional[str], defaults: Optional[Dict[str, Any]] = None) -> Tuple[Dict[str, bytes], str]:
    """Packs a scene file and every file it reads into ``({relative path: bytes}, relative
    path of the scene file)``. ``None`` packs the built-in default scene."""
    if scene_path is None:
        return {"caustic.xml": caustic.DEFAULT_SCENE_XML.encode()}, "caustic.xml"
    scene = caustic.load(scene_path, **(defaults or {}))
    main_file = os.path.abspath(scene_path)
    files = [main_file] + [os.path.abspath(f) for f in scene.files]
    root = _common_root(files)
    bundle = {}
    for f in files:
        with open(f, "rb") as fh:
            bundle[os.path.relpath(f, root)] = fh.read()
    return bundle, os.path.relpath(main_file, root)


# Per worker process: bundle digest -> (temporary directory, loaded scene).
_SCENES: Dict[str, Tuple[tempfile.TemporaryDirectory, caustic.Scene]] = {}


def _bundle_digest(bundle: Dict[str, bytes], main: str, defaults: Dict[str, Any]) -> str:
    h = hashlib.sha256()
    for k in sorted(bundle):
        h.update(k.encode() + b"\0" + hashlib.sha256(bundle[k]).digest())
    h.update(main.encode() + repr(sorted(defaults.items())).encode())
    return h.hexdigest()


def _unpack_and_load(bundle: Dict[str, bytes], main: str, defaults: Dict[str, Any], root: str) -> caustic.Scene:
    for rel, data in bundle.items():
        if os.path.isabs(rel) or ".." in rel.split(os.sep):
            raise ValueError(f"scene bundle holds an unsafe path '{rel}'")
        dst = os.path.join(root, rel)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        with open(dst, "wb") as fh:
            fh.write(data)
    return caustic.load(os.path.join(root, main), **defaults)


def _worker_scene(bundle: Dict[str, bytes], main: str, defaults: Dict[str, Any], digest: str) -> caustic.Scene:
    hit = _SCENES.get(digest)
    if hit is not None:
        return hit[1]
    tmp = tempfile.TemporaryDirectory(prefix="caustic-ray-")
    scene = _unpack_and_load(bundle, main, defaults, tmp.name)
    # One scene per process is kept (renders rarely interleave); free the previous one.
    for old in list(_SCENES):
        _SCENES.pop(old)[0].cleanup()
    _SCENES[digest] = (tmp, scene)
    return scene


def _render_batch(bundle, main, defaults, digest, integrator, params, seed, first, count, threads, fault):
    """The task body: one batch of passes, returned as PassBuffer bytes."""
    if fault == "raise":
        raise RuntimeError(f"injected failure of passes {first}..{first + count}")
    if fault == "exit":
        os._exit(17)
    scene = _worker_scene(bundle, main, defaults, digest)
    buf = caustic.render_passes(scene, first, count, integrator=integrator, seed=seed, threads=threads, **params)
    return buf.to_bytes()


def render(
    scene_path: Optional[str],
    integrator: Optional[str] = None,
    passes: Optional[int] = None,
    *,
    address: Optional[str] = None,
    batch_passes: Optional[int] = None,
    time: Optional[float] = None,
    seed: Optional[int] = None,
    defaults: Optional[Dict[str, Any]] = None,
    params: Optional[Dict[str, Any]] = None,
    threads_per_task: int = 1,
    max_in_flight: Optional[int] = None,
    max_attempts: int = 4,
    output: Sequence[str] = (),
    output_every: float = 10.0,
    fail_first_attempt: Optional[Dict[int, str]] = None,
    progress: Optional[Any] = None,
) -> DistributedResult:
    """Renders passes ``0 .. passes`` of ``scene_path`` (None: the built-in scene) on Ray.

    integrator, params, seed, defaults -- as :func:`caustic.render` / :func:`caustic.load`.
    passes -- total passes (None: until ``time`` runs out; then ``time`` is required).
    address -- a Ray cluster address for ``ray.init`` (None: the running/local Ray).
    batch_passes -- passes per task (default: passes / (4 x task slots), a slot being
        threads_per_task CPUs; at least 1; 4 without a pass count).
    threads_per_task -- render threads (and Ray CPUs) per task.
    output -- image paths written every ``output_every`` seconds and at the end.
    progress -- ``progress(passes_merged, passes_total_or_None, seconds)`` after each merge.
    """
    import ray

    if passes is None and time is None:
        raise ValueError("give passes= or time= (a render without either would not end)")
    if passes is not None and passes < 1:
        raise ValueError(f"passes must be >= 1, got {passes}")
    if time is not None and not (time > 0 and math.isfinite(time)):
        raise ValueError(f"time must be a positive number of seconds, got {time}")
    if max_attempts < 1:
        raise ValueError("max_attempts must be >= 1")
    if threads_per_task < 1:
        raise ValueError("threads_per_task must be >= 1")
    if max_in_flight is not None and max_in_flight < 1:
        raise ValueError("max_in_flight must be >= 1")
    defaults = dict(defaults or {})
    params = dict(params or {})
    fail_first_attempt = dict(fail_first_attempt or {})
    for ext in (os.path.splitext(o)[1].lower() for o in output):
        if ext not in (".exr", ".pfm", ".png"):
            raise ValueError(f"unsupported output format '{ext}' (expected .exr, .pfm or .png)")

    if batch_passes is not None and batch_passes < 1:
        raise ValueError("batch_passes must be >= 1")
    # Check the scene and the settings on the driver first, loading the scene from its bundle
    # exactly as a worker will: scene errors surface here, not in tasks, and a scene that
    # reads a file outside the bundle (an absolute path) is refused.
    bundle, main = bundle_scene(scene_path, defaults)
    digest = _bundle_digest(bundle, main, defaults)
    with tempfile.TemporaryDirectory(prefix="caustic-bundle-check-") as tmp:
        local = _unpack_and_load(bundle, main, defaults, tmp)
        outside = [f for f in local.files if not os.path.abspath(f).startswith(os.path.abspath(tmp) + os.sep)]
        if outside:
            raise ValueError(
                f"the scene reads {outside[0]} by an absolute path: workers only get the scene's bundle "
                "(no shared filesystem); refer to it relative to the scene file"
            )
        probe = caustic.render_passes(local, 0, 0, integrator=integrator, seed=seed, **params)

    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
    node_cpus = [n.get("Resources", {}).get("CPU", 0) for n in ray.nodes() if n.get("Alive")]
    if node_cpus and threads_per_task > max(node_cpus):
        raise ValueError(
            f"threads_per_task={threads_per_task} fits no node (the largest has {int(max(node_cpus))} CPUs): "
            "the tasks could never be scheduled"
        )
    slots = max(1, cpus // threads_per_task)
    if batch_passes is None:
        batch_passes = max(1, math.ceil(passes / (4 * slots))) if passes is not None else 4
    if max_in_flight is None:
        max_in_flight = 2 * slots
    n_batches = math.ceil(passes / batch_passes) if passes is not None else None

    def batch_range(i: int) -> Tuple[int, int]:
        first = i * batch_passes
        count = batch_passes if passes is None else min(batch_passes, passes - first)
        return first, count

    task = ray.remote(num_cpus=threads_per_task, max_retries=0)(_render_batch)
    bundle_ref = ray.put(bundle)
    acc = caustic.PassBuffer.empty(probe.integrator, probe.seed, probe.width, probe.height)
    merged = set()
    attempts: Dict[int, int] = {}
    failures: List[Tuple[int, int, str]] = []
    queue: List[int] = []  # batches to (re)submit, lowest first
    next_batch = 0
    in_flight: Dict[Any, Tuple[int, int]] = {}
    submitted = 0
    start = _time.monotonic()
    last_output = start
    interrupted = False

    def write_outputs():
        if output:
            # The buffer writes its extra channels (moment, aov) beside RGB in .exr outputs.
            for o in output:
                acc.write(o)

    def submit(i: int):
        nonlocal submitted
        a = attempts.get(i, 0)
        attempts[i] = a + 1
        first, count = batch_range(i)
        fault = fail_first_attempt.get(i) if a == 0 else None
        ref = task.remote(bundle_ref, main, defaults, digest, integrator, params, seed, first, count,
                          threads_per_task, fault)
        in_flight[ref] = (i, a)
        submitted += 1

    try:
        while True:
            out_of_time = time is not None and _time.monotonic() - start >= time
            if out_of_time:
                interrupted = n_batches is None or len(merged) < n_batches
                break
            while len(in_flight) < max_in_flight:
                if queue:
                    submit(queue.pop(0))
                elif n_batches is None or next_batch < n_batches:
                    submit(next_batch)
                    next_batch += 1
                else:
                    break
            if not in_flight:
                break  # every batch merged
            wait = 1.0 if time is None else max(0.0, min(1.0, time - (_time.monotonic() - start)))
            ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=wait)
            for ref in ready:
                i, a = in_flight.pop(ref)
                try:
                    buf = caustic.PassBuffer.from_bytes(ray.get(ref))
                    first, count = batch_range(i)
                    if buf.ranges != [(first, first + count)]:
                        raise RuntimeError(f"batch {i} returned passes {buf.ranges}, expected {first}..{first + count}")
                except (ray.exceptions.RayError, RuntimeError, ValueError) as e:
                    if isinstance(getattr(e, "cause", None), caustic.SceneError):
                        raise e.cause from e  # the scene itself is wrong: retrying cannot help
                    failures.append((i, a, str(e).strip().splitlines()[-1] if str(e).strip() else type(e).__name__))
                    if attempts[i] >= max_attempts:
                        raise RuntimeError(
                            f"batch {i} (passes {batch_range(i)}) failed {attempts[i]} times; last error: {e}"
                        ) from e
                    queue.append(i)
                    queue.sort()
                    continue
                if i in merged:
                    continue  # a duplicate result (cannot happen with max_retries=0; kept safe)
                acc.merge(buf)
                merged.add(i)
                if progress is not None:
                    progress(acc.passes, passes, _time.monotonic() - start)
            if output and _time.monotonic() - last_output >= output_every:
                write_outputs()
                last_output = _time.monotonic()
    except KeyboardInterrupt:
        # Ctrl-C: keep what was merged (written below), as a local render does.
        interrupted = True
    finally:
        seconds = _time.monotonic() - start
        # Tasks still in flight (time budget, Ctrl-C, an error) are left to finish on the
        # cluster and their results dropped with the references. Not cancelled: in Ray 2.40 a
        # cancellation racing with the task's completion reply kills the driver process
        # ("Check failed: it != submissible_tasks_.end()", ray-project/ray#54798, fixed in
        # later releases); seen here as a test run that vanished with exit status 1.
        in_flight.clear()
    write_outputs()
    samples = acc.passes * acc.width * acc.height
    return DistributedResult(
        image=acc.image(),
        buffer=acc,
        passes=acc.passes,
        seconds=seconds,
        samples_per_second=samples / max(seconds, 1e-9),
        tasks_submitted=submitted,
        failures=failures,
        interrupted=interrupted,
    )


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m caustic.distributed`` (what ``caustic render --ray ADDRESS`` runs)."""
    ap = argparse.ArgumentParser(prog="python -m caustic.distributed", description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?", help="scene file (default: the built-in scene)")
    ap.add_argument("--address", default=None, help="Ray cluster address (default: start/attach local Ray)")
    ap.add_argument("--integrator", default=None)
    ap.add_argument("--passes", type=int, default=None, help="passes in total (path: samples per pixel)")
    ap.add_argument("--time", type=float, default=None, help="time budget in seconds")
    ap.add_argument("--batch", type=int, default=None, help="passes per task")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--threads-per-task", type=int, default=1)
    ap.add_argument("-D", dest="define", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("-P", dest="param", action="append", default=[], metavar="NAME=VALUE",
                    help="integrator parameter (int, float, true/false or text)")
    ap.add_argument("-o", "--output", action="append", default=[])
    ap.add_argument("--output-every", type=float, default=10.0)
    ap.add_argument("-q", "--quiet", action="store_true")
    a = ap.parse_args(argv)

    def kv(items, what):
        out = {}
        for it in items:
            k, sep, v = it.partition("=")
            if not sep or not k.strip():
                ap.error(f"{what} expects NAME=VALUE, got '{it}'")
            out[k.strip()] = v
        return out

    def typed(v: str):
        if v in ("true", "false"):
            return v == "true"
        for conv in (int, float):
            try:
                return conv(v)
            except ValueError:
                pass
        return v

    params = {k: typed(v) for k, v in kv(a.param, "-P").items()}
    if a.passes is None and a.time is None:
        # As a local render: the progressive integrators' `passes`, else the sample count.
        try:
            scene = caustic.load(a.scene, **kv(a.define, "-D")) if a.scene else caustic.load_default(**kv(a.define, "-D"))
        except caustic.SceneError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        progressive = (a.integrator or scene.integrator) in ("ppm", "sppm", "pppm")
        if progressive and (scene.passes is None or a.integrator is not None):
            print("error: give --passes N or --time SECONDS for a progressive integrator", file=sys.stderr)
            return 2
        a.passes = scene.passes if progressive else scene.spp
    outputs = a.output or [(os.path.splitext(os.path.basename(a.scene))[0] if a.scene else "caustic") + ext
                           for ext in (".exr", ".png")]

    def show(done, total, secs):
        if not a.quiet:
            print(f"\rcaustic: {done}/{total if total else '?'} passes merged, {secs:.1f}s", end="", file=sys.stderr)

    try:
        res = render(a.scene, a.integrator, a.passes, address=a.address, batch_passes=a.batch, time=a.time,
                     seed=a.seed, defaults=kv(a.define, "-D"), params=params,
                     threads_per_task=a.threads_per_task, output=outputs, output_every=a.output_every,
                     progress=show)
    except (caustic.SceneError, ValueError, TypeError, OverflowError) as e:
        print(f"\nerror: {e}", file=sys.stderr)
        return 2
    except (RuntimeError, OSError) as e:
        print(f"\nerror: {e}", file=sys.stderr)
        return 1
    print(f"\ncaustic: {'time budget reached' if res.interrupted else 'done'}: {res.passes} passes in "
          f"{res.seconds:.2f}s ({res.samples_per_second / 1e6:.3f} M samples/s, {res.tasks_submitted} tasks, "
          f"{len(res.failures)} retried), wrote {', '.join(outputs)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
