#!/usr/bin/env python3
"""caustic compare: an HTML report comparing caustic's estimators on one scene at equal time.

Each integrator renders the scene for the same wall-clock budget (--time) and a few shorter ones
(--steps: --time/8, /4, /2 and --time for the default 4). Its RMSE against a reference, the samples
per pixel (passes for ppm/sppm/pppm) and the samples per second (both as caustic's final status
line reports them) go into a table; the renders and their error images are shown side by side,
and RMSE against time is plotted (log-log).

Usage
-----
  python3 bench/compare.py [--scene SCENE.xml] [--res 128] [--time 30] [--steps 4]
      [--integrators path lighttracer bdpt vcm bpm vcm:ppm sppm]
      [--reference REF.pfm | --reference-time 600] [--threads 2] [--seed 7]
      [--exposure 0] [--embed] [--out target/compare/report.html]

Without --scene it renders caustic's built-in default scene, like bench/equal_time.py. The
reference is rendered once by caustic's path tracer for --reference-time seconds and cached under
target/compare/refs/ (keyed by scene name, content hash, resolution and reference time; delete the
file to render it again); --reference uses another PFM of the same size instead. As in
bench/equal_time.py, pixels where the reference exceeds --light-threshold (1.5: pixels that see the
light directly) are left out of the RMSE; they are grey in the error images.

Outputs: --out (the HTML page), NAME_rmse_time.png (the plot) and NAME.json (all numbers) next to
it, and NAME_files/ with every render (PFM), its tonemapped PNG and its error image. The page refers
to those files by relative paths (copy the folder along with it), or inlines them with --embed.
Times in the table are the whole caustic process measured from outside (scene load, preprocess and
rendering), which is what caustic's --time budget covers; caustic's own render time is beside it.
"""

from __future__ import annotations

import argparse
import base64
import datetime
import hashlib
import html
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

DEFAULT_SCENE_NAME = "cornell_caustic"  # bench/equal_time.py's name for the built-in scene
REFERENCE_SEED = 1_000_003  # as bench/equal_time.py


def safe_name(integrator: str) -> str:
    """A file-name-safe form of an integrator name ("vcm:ppm" -> "vcm_ppm")."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", integrator)


def step_times(total: float, steps: int) -> list[float]:
    """The budgets total/2^(steps-1), ..., total/2, total."""
    return [total / 2 ** (steps - 1 - k) for k in range(steps)]


def fmt_seconds(t: float) -> str:
    return f"{t:g}"


def reference_cache_path(work: Path, name: str, scene: str | None, res: int, seconds: float) -> Path:
    if scene:
        digest = hashlib.sha1(Path(scene).read_bytes()).hexdigest()[:10]
    else:
        digest = "builtin"
    return work / "refs" / f"{name}_{res}_path_{fmt_seconds(seconds)}s_{digest}.pfm"


def git_revision() -> str | None:
    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=common.REPO_ROOT, capture_output=True,
                           text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return (r.stdout.strip() or None) if r.returncode == 0 else None


def stderr_tail(text: str, lines: int = 6) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


def main() -> int:
    common.ensure_venv_and_reexec(__file__)
    common.ensure_packages({"numpy": "numpy", "matplotlib": "matplotlib"})
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from equal_time import read_pfm

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", help="Mitsuba XML scene (default: caustic's built-in scene)")
    ap.add_argument("--res", type=int, default=128, help="image width and height (-D res=...)")
    ap.add_argument("--time", type=float, default=30.0, help="equal-time budget per integrator, seconds")
    ap.add_argument("--steps", type=int, default=4,
                    help="budgets for the RMSE-vs-time plot: --time/2^(steps-1), ..., --time/2, --time")
    ap.add_argument("--integrators", nargs="+",
                    default=["path", "lighttracer", "bdpt", "vcm", "bpm", "vcm:ppm", "sppm"])
    ap.add_argument("--reference", type=Path, help="reference image (PFM, same size); default: rendered by path")
    ap.add_argument("--reference-time", type=float, default=600.0,
                    help="budget of the cached path-traced reference, seconds")
    ap.add_argument("--light-threshold", type=float, default=1.5,
                    help="pixels whose reference (mean of r,g,b) reaches this are left out of the RMSE")
    ap.add_argument("--threads", type=int, help="caustic --threads (default: all cores)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--exposure", type=float, default=0.0, help="exposure in stops for the PNGs")
    ap.add_argument("--embed", action="store_true", help="inline the images into the HTML (data: URIs)")
    ap.add_argument("--out", type=Path, default=common.REPO_ROOT / "target" / "compare" / "report.html")
    ap.add_argument("--caustic", help="caustic binary (default: target/release/caustic, built if missing)")
    args = ap.parse_args()

    if args.time <= 0 or args.reference_time <= 0:
        raise SystemExit("--time and --reference-time must be positive")
    if args.steps < 1:
        raise SystemExit("--steps must be at least 1")
    if args.res < 1:
        raise SystemExit("--res must be at least 1")
    if args.scene and not Path(args.scene).is_file():
        raise SystemExit(f"scene {args.scene} not found")
    if args.reference and not args.reference.is_file():
        raise SystemExit(f"reference {args.reference} not found")
    if args.reference and args.reference.suffix.lower() != ".pfm":
        raise SystemExit(f"reference {args.reference}: only PFM images are read (write one with caustic -o X.pfm)")
    binary = common.ensure_caustic_binary(args.caustic)
    if binary is None:
        raise SystemExit("caustic binary not found")

    command_line = "python3 " + " ".join([common.rel(sys.argv[0]), *map(shlex.quote, sys.argv[1:])])
    started = datetime.datetime.now().astimezone()
    name = Path(args.scene).stem if args.scene else DEFAULT_SCENE_NAME
    scene_label = common.rel(args.scene) if args.scene else f"built-in default scene ({DEFAULT_SCENE_NAME})"
    out = args.out.resolve()
    out_dir = out.parent
    files = out_dir / f"{out.stem}_files"
    files.mkdir(parents=True, exist_ok=True)
    plot_path = out_dir / f"{out.stem}_rmse_time.png"
    json_path = out_dir / f"{out.stem}.json"
    work = common.REPO_ROOT / "target" / "compare"
    times = step_times(args.time, args.steps)

    # --- reference ------------------------------------------------------------------------------
    ref_info: dict = {}
    if args.reference:
        ref_path = args.reference.resolve()
        ref_info = {"path": str(ref_path), "source": "given (--reference)"}
    else:
        ref_path = reference_cache_path(work, name, args.scene, args.res, args.reference_time)
        meta_path = ref_path.with_suffix(".json")
        if not ref_path.exists():
            ref_path.parent.mkdir(parents=True, exist_ok=True)
            common.log(f"rendering the path-traced reference for {args.reference_time:g} s -> {common.rel(ref_path)}")
            r = common.render_caustic(binary, args.scene, args.res, args.reference_time, "path", REFERENCE_SEED,
                                      ref_path, args.threads)
            sys.stderr.write(r.stderr)
            if r.returncode != 0:
                raise SystemExit(f"the reference render failed (exit {r.returncode}): {shlex.join(r.cmd)}")
            meta_path.write_text(json.dumps({
                "integrator": "path", "budget_s": args.reference_time, "wall_s": round(r.wall_s, 2),
                "spp": r.spp, "seed": REFERENCE_SEED, "threads": args.threads, "date": started.isoformat(),
                "command": shlex.join(r.cmd),
            }, indent=2) + "\n")
        else:
            common.log(f"using the cached reference {common.rel(ref_path)}")
        ref_info = {"path": str(ref_path), "source": f"path tracer, {args.reference_time:g} s budget (cached)"}
        if meta_path.exists():
            try:
                ref_info["meta"] = json.loads(meta_path.read_text())
            except (OSError, ValueError):
                pass
    ref = read_pfm(ref_path)
    if ref.shape[:2] != (args.res, args.res):
        raise SystemExit(f"reference {ref_path} is {ref.shape[1]}x{ref.shape[0]}, the renders {args.res}x{args.res}")
    mask = ref.mean(2) < args.light_threshold
    if not mask.any():
        raise SystemExit(f"every reference pixel reaches --light-threshold {args.light_threshold}: nothing to compare")
    excluded = int((~mask).sum())

    warnings = []
    if not args.reference and args.reference_time < 10 * args.time:
        warnings.append(f"the reference had only {args.reference_time:g} s (< 10x --time): its own noise may "
                        "dominate the RMSE of the best estimators and flatten their curves")
    for w in warnings:
        common.log(f"warning: {w}")

    n_runs = len(args.integrators) * len(times)
    common.log(f"{len(args.integrators)} integrators x budgets {', '.join(fmt_seconds(t) for t in times)} s: "
               f"{n_runs} renders, about {sum(times) * len(args.integrators):.0f} s")

    # --- renders (budgets outer, so slow drifts of the machine's load hit every integrator alike) --
    runs: list[dict] = []
    for seconds in times:
        for integ in args.integrators:
            pfm = files / f"{safe_name(integ)}_{fmt_seconds(seconds)}s.pfm"
            r = common.render_caustic(binary, args.scene, args.res, seconds, integ, args.seed, pfm, args.threads)
            if integ in common.PROGRESSIVE_INTEGRATORS:
                pfm.with_suffix(".ckpt").unlink(missing_ok=True)  # the checkpoint written beside the output
            run = {"integrator": integ, "budget_s": seconds, "wall_s": round(r.wall_s, 3), "pfm": str(pfm),
                   "returncode": r.returncode, "command": shlex.join(r.cmd), **(r.final or {})}
            if r.returncode != 0 or not pfm.exists():
                run["error"] = stderr_tail(r.stderr) or f"exit status {r.returncode}"
                common.log(f"{integ:>12} {fmt_seconds(seconds):>6}s FAILED (exit {r.returncode}): {run['error']}")
                runs.append(run)
                continue
            img = read_pfm(pfm)
            if img.shape != ref.shape:
                run["error"] = f"image shape {img.shape} differs from the reference's {ref.shape}"
                common.log(f"{integ:>12}: {run['error']}")
                runs.append(run)
                continue
            d = (img - ref)[mask]
            run["rmse"] = float(np.sqrt((d ** 2).mean()))
            run["mean_rel_err"] = float((img[mask].mean() - ref[mask].mean()) / max(ref[mask].mean(), 1e-30))
            count = f"{r.spp} {'passes' if run.get('passes') is not None else 'spp'}"
            common.log(f"{integ:>12} {fmt_seconds(seconds):>6}s wall {r.wall_s:6.2f}s {count:>12} "
                       f"RMSE {run['rmse']:.5f}")
            runs.append(run)

    final = {x["integrator"]: x for x in runs if x["budget_s"] == times[-1]}
    ok = [x for x in final.values() if "rmse" in x]
    best = min((x["rmse"] for x in ok), default=None)
    for x in ok:
        x["rel_to_best"] = x["rmse"] / best if best else None

    # Convergence slope (log RMSE per log wall time) where there are two budgets or more.
    slopes: dict[str, float] = {}
    for integ in args.integrators:
        pts = [(x["wall_s"], x["rmse"]) for x in runs if x["integrator"] == integ and x.get("rmse", 0) > 0]
        if len(pts) >= 2:
            lx = np.log([p[0] for p in pts])
            ly = np.log([p[1] for p in pts])
            if np.ptp(lx) > 0:
                slopes[integ] = float(np.polyfit(lx, ly, 1)[0])

    # --- images ---------------------------------------------------------------------------------
    def write_png(img, path: Path) -> None:
        x = np.clip(img * 2.0 ** args.exposure, 0.0, 1.0)
        srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
        plt.imsave(path, np.clip(srgb, 0.0, 1.0))

    cmap = plt.get_cmap("inferno")
    abs_err = {}
    for integ, x in final.items():
        if "rmse" in x:
            abs_err[integ] = np.abs(read_pfm(Path(x["pfm"])) - ref).mean(2)
    pooled = np.concatenate([e[mask] for e in abs_err.values()]) if abs_err else np.zeros(1)
    vmax = float(np.percentile(pooled, 99)) if pooled.size else 0.0
    vmax = vmax if vmax > 0 else max(float(pooled.max()), 1e-6)
    norm = matplotlib.colors.Normalize(vmin=0.0, vmax=vmax, clip=True)

    ref_png = files / "reference.png"
    write_png(ref, ref_png)
    ref_copy = files / "reference.pfm"  # so that the report's folder holds everything it links to
    if ref_copy.resolve() != ref_path.resolve():
        shutil.copyfile(ref_path, ref_copy)
    for integ, x in final.items():
        if "rmse" not in x:
            continue
        png = files / f"{safe_name(integ)}.png"
        write_png(read_pfm(Path(x["pfm"])), png)
        rgba = cmap(norm(abs_err[integ]))
        rgba[~mask] = (0.5, 0.5, 0.5, 1.0)
        err_png = files / f"{safe_name(integ)}_error.png"
        plt.imsave(err_png, rgba)
        x["png"], x["error_png"] = str(png), str(err_png)

    colorbar_png = files / "error_colorbar.png"
    fig = plt.figure(figsize=(4.5, 1.0))
    ax = fig.add_axes((0.05, 0.6, 0.9, 0.3))
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), cax=ax, orientation="horizontal",
                 label="|render - reference| (mean of r, g, b)")
    fig.savefig(colorbar_png, dpi=100)
    plt.close(fig)

    # --- plot -----------------------------------------------------------------------------------
    fig, ax = plt.subplots(figsize=(6, 4.2))
    plotted = False
    for integ in args.integrators:
        pts = [(x["wall_s"], x["rmse"]) for x in runs if x["integrator"] == integ and x.get("rmse", 0) > 0]
        if pts:
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=integ)
            plotted = True
    if plotted and best:
        walls = [x["wall_s"] for x in runs if "rmse" in x]
        t0, t1 = min(walls), max(walls)
        if t1 > t0:
            anchor = min(ok, key=lambda x: x["rmse"])
            ts = np.array([t0, t1])
            ax.loglog(ts, anchor["rmse"] * np.sqrt(anchor["wall_s"] / ts), ":", color="grey", label=r"$\propto t^{-1/2}$")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("RMSE vs reference")
    threads_label = f"{args.threads} threads" if args.threads else f"all cores ({os.cpu_count()})"
    ax.set_title(f"{name}, {args.res}x{args.res}, {threads_label}")
    ax.grid(True, which="both", alpha=0.3)
    if plotted:
        ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(plot_path, dpi=110)
    plt.close(fig)

    # --- HTML -----------------------------------------------------------------------------------
    referenced: list[Path] = []

    def src(path: Path) -> str:
        referenced.append(path)
        if args.embed:
            return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")
        return html.escape(os.path.relpath(path, out_dir).replace(os.sep, "/"))

    def href(path: Path) -> str:
        referenced.append(path)
        return html.escape(os.path.relpath(path, out_dir).replace(os.sep, "/"))

    esc = html.escape
    width = max(192, min(args.res, 384))
    e = []
    e.append(f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>caustic compare: {esc(name)}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2em; color: #222; max-width: 1400px; }}
code, pre {{ font-family: ui-monospace, monospace; font-size: 0.9em; }}
pre {{ background: #f4f4f4; padding: 0.6em; white-space: pre-wrap; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
th, td {{ border: 1px solid #ccc; padding: 0.3em 0.7em; text-align: right; }}
th {{ background: #eee; }} td:first-child, th:first-child {{ text-align: left; }}
tr.best td {{ font-weight: bold; background: #eef7ee; }}
td.fail {{ color: #a00; text-align: left; white-space: pre-wrap; font-family: ui-monospace, monospace; }}
.grid {{ display: flex; flex-wrap: wrap; gap: 1em; }}
figure {{ margin: 0; }} figcaption {{ font-size: 0.85em; text-align: center; }}
figure img {{ width: {width}px; image-rendering: pixelated; display: block; }}
dt {{ font-weight: bold; }} .muted {{ color: #666; font-size: 0.9em; }}
</style></head><body>
<h1>caustic compare: {esc(name)}, {args.res}&times;{args.res}, {fmt_seconds(args.time)} s per integrator</h1>
<p>{esc(started.strftime('%Y-%m-%d %H:%M:%S %Z'))}; caustic {esc(common.rel(binary))}""")
    rev = git_revision()
    if rev:
        e.append(f" (git {esc(rev)}; the working tree may differ)")
    e.append(f"""; {esc(threads_label)}.</p>
<pre>{esc(command_line)}</pre>
<dl>
<dt>Scene</dt><dd>{esc(scene_label)}, <code>-D res={args.res}</code>, seed {args.seed}</dd>
<dt>Reference</dt><dd>{esc(common.rel(ref_path))}: {esc(ref_info['source'])}""")
    meta = ref_info.get("meta")
    if meta:
        e.append(f", {meta.get('spp')} spp in {meta.get('wall_s')} s on {esc(str(meta.get('date', '?'))[:10])}")
    e.append(f""".</dd>
<dt>RMSE</dt><dd>over the pixels and channels where the reference's mean of r, g, b is below
{args.light_threshold:g} ({excluded} of {args.res * args.res} pixels left out: they see the light directly,
and their error is the pixel coverage of the light's edge, the same for every estimator).</dd>
</dl>
{''.join(f"<p><strong>Warning:</strong> {esc(w)}.</p>" for w in warnings)}
<h2>Equal time: {fmt_seconds(args.time)} s</h2>
<table><tr><th>integrator</th><th>RMSE</th><th>relative to best</th><th>mean bias</th><th>spp / passes</th>
<th>M samples/s</th><th>time (s)</th><th>caustic's render time (s)</th><th>notes</th></tr>
""")
    for integ in args.integrators:
        x = final.get(integ)
        if x is None:
            continue
        if "rmse" not in x:
            e.append(f"<tr><td>{esc(integ)}</td><td class='fail' colspan='8'>failed: {esc(x['error'])}</td></tr>\n")
            continue
        cls = " class='best'" if x["rmse"] == best else ""
        count = f"{x['passes']} passes" if x.get("passes") is not None else (
            f"{x['spp']} spp" if x.get("spp") is not None else "?")
        msps = f"{x['msamples_per_s']:.3f}" if x.get("msamples_per_s") is not None else "&mdash;"
        notes = []
        if x.get("photons") is not None:
            notes.append(f"{esc(x['photons'])} photons, mean radius {x['mean_radius']:.3g}")
        if x.get("status") and x["status"] != "time budget reached":
            notes.append(esc(x["status"]))
        elapsed = f"{x['elapsed_s']:.2f}" if x.get("elapsed_s") is not None else "?"
        e.append(f"<tr{cls}><td>{esc(integ)}</td><td>{x['rmse']:.5f}</td><td>{x['rel_to_best']:.2f}&times;</td>"
                 f"<td>{x['mean_rel_err'] * 100:+.2f} %</td><td>{count}</td><td>{msps}</td>"
                 f"<td>{x['wall_s']:.2f}</td><td>{elapsed}</td><td>{'; '.join(notes)}</td></tr>\n")
    e.append("""</table>
<p class="muted">Mean bias: relative difference of the image mean (over the compared pixels) from the
reference's. spp / passes and M samples/s are caustic's final status line; the progressive integrators
(ppm, sppm, pppm) report passes and photons instead. Time: the whole caustic process, measured from
outside (what --time budgets).</p>
<h2>Images</h2>
<p class="muted">Tonemapped: linear &times; 2^exposure (""" + f"{args.exposure:g}" + """ stops), clipped
to [0, 1], sRGB. Below each render: |render &minus; reference| in false colour, on one scale for
all (see the bar; grey: pixels left out of the RMSE).</p>
<div class="grid">
""")
    ref_link = "" if args.embed else f" (<a href='{href(ref_copy)}'>PFM</a>)"
    e.append(f"<figure><img src='{src(ref_png)}' alt='reference'><figcaption>reference{ref_link}</figcaption>"
             "</figure>\n")
    for integ in args.integrators:
        x = final.get(integ)
        if not x or "png" not in x:
            continue
        pfm_link = "" if args.embed else f" (<a href='{href(Path(x['pfm']))}'>PFM</a>)"
        e.append(f"<figure><img src='{src(Path(x['png']))}' alt='{esc(integ)}'>"
                 f"<img src='{src(Path(x['error_png']))}' alt='{esc(integ)} error'>"
                 f"<figcaption>{esc(integ)}: RMSE {x['rmse']:.5f}{pfm_link}</figcaption></figure>\n")
    e.append(f"""</div>
<p><img src='{src(colorbar_png)}' alt='error scale'></p>
<h2>RMSE against time</h2>
<p><img src='{src(plot_path)}' alt='RMSE vs time, log-log'></p>
<table><tr><th>integrator</th>""")
    e.append("".join(f"<th>{fmt_seconds(t)} s</th>" for t in times))
    e.append("<th>slope</th></tr>\n")
    for integ in args.integrators:
        cells = []
        for t in times:
            x = next((y for y in runs if y["integrator"] == integ and y["budget_s"] == t), None)
            if x is None or "rmse" not in x:
                cells.append("<td>failed</td>")
            else:
                cells.append(f"<td>{x['rmse']:.5f} <span class='muted'>({x['wall_s']:.1f} s, {x['spp']}"
                             f"{' passes' if x.get('passes') is not None else ' spp'})</span></td>")
        slope = f"{slopes[integ]:+.2f}" if integ in slopes else "&mdash;"
        e.append(f"<tr><td>{esc(integ)}</td>{''.join(cells)}<td>{slope}</td></tr>\n")
    e.append(f"""</table>
<p class="muted">Slope: least-squares slope of log RMSE against log wall time (&minus;0.5 for an unbiased
estimator whose error is all variance; flatter where bias dominates). Every number is in
<a href='{href(json_path)}'>{esc(json_path.name)}</a>.</p>
</body></html>
""")

    report = {
        "command": command_line, "date": started.isoformat(), "scene": args.scene, "name": name, "res": args.res,
        "threads": args.threads, "seed": args.seed, "budgets_s": times, "reference": ref_info,
        "light_threshold": args.light_threshold, "excluded_pixels": excluded, "slopes": slopes, "warnings": warnings,
        "runs": runs,
    }
    json_path.write_text(json.dumps(report, indent=2) + "\n")
    out.write_text("".join(e))
    missing = [p for p in referenced if not p.exists()]
    if missing:
        raise SystemExit(f"internal error: the report refers to missing files: {', '.join(map(str, missing))}")
    common.log(f"wrote {common.rel(out)} ({len(set(referenced))} files referenced, all present), "
               f"{common.rel(plot_path)}, {common.rel(json_path)}")

    # --- text summary on stdout -----------------------------------------------------------------
    print(f"\ncaustic compare on {name} ({args.res}x{args.res}), {fmt_seconds(args.time)} s each, "
          f"RMSE against {common.rel(ref_path)}")
    print(f"{'integrator':>12} {'RMSE':>9} {'rel':>6} {'spp/passes':>14} {'M samples/s':>12} {'time':>7}")
    for integ in args.integrators:
        x = final.get(integ)
        if x is None:
            continue
        if "rmse" not in x:
            print(f"{integ:>12} failed: {x['error'].splitlines()[-1] if x['error'] else ''}")
            continue
        count = f"{x['passes']} passes" if x.get("passes") is not None else f"{x.get('spp')} spp"
        msps = f"{x['msamples_per_s']:.3f}" if x.get("msamples_per_s") is not None else "-"
        print(f"{integ:>12} {x['rmse']:9.5f} {x['rel_to_best']:5.2f}x {count:>14} {msps:>12} {x['wall_s']:6.2f}s")
    failed = [x for x in runs if "error" in x]
    if failed:
        common.log(f"{len(failed)} of {len(runs)} renders failed (see the report)")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
