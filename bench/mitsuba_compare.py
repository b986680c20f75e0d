#!/usr/bin/env python3
"""Compare caustic against Mitsuba 3 on the same Mitsuba XML scenes.

Run from anywhere with the system python3; the script creates/uses the
virtual environment bench/.venv (pip-installing mitsuba==3.9.* and numpy on
first use) and re-executes itself inside it. For Mitsuba's `llvm_ad_rgb`
variant it unpacks Debian's libllvm19 into bench/.venv/llvm (apt-get download
+ dpkg -x, nothing is installed system-wide) and points DRJIT_LIBLLVM_PATH at
it; if that fails the script falls back to `scalar_rgb` and says so.

Usage
-----
  # statistical comparison, both sides rendered --runs times with different seeds
  python3 bench/mitsuba_compare.py compare scenes/cbox.xml [more.xml ...] \
      --spp 64 --runs 8 [--width 64 --height 64] [--caustic target/release/caustic] \
      [-D name=value ...] [--max-depth 8] [--json out.json] [--save-images DIR]

  # Mitsuba reference for a Rust z-test: DIR/NAME.ref.exr, DIR/NAME.var.exr, DIR/NAME.json
  python3 bench/mitsuba_compare.py reference scenes/cbox.xml --out tests/refs \
      --spp 256 --runs 32 [--width 32 --height 32]

  # end-to-end timing: Mitsuba scalar_rgb and llvm_ad_rgb vs caustic, same XML/spp
  python3 bench/mitsuba_compare.py bench scenes/cbox.xml --spp 64

Common options: --variant {auto,llvm_ad_rgb,scalar_rgb} (compare/reference),
--threads N (Mitsuba/Dr.Jit thread count; passed to caustic as --threads N and
RAYON_NUM_THREADS), --caustic-arg ARG (extra `caustic render` argument,
repeatable), --alpha (z-test level, default 1e-3).

How scenes are prepared
-----------------------
Every scene is rewritten to a temporary copy next to the original
(`.NAME.compare-PID.xml`, so relative paths keep working; removed afterwards):
  * each <film> gets <rfilter type="box"/> (compare/reference; radius 0.5, so
    every sample lands in exactly one pixel and pixels are independent),
  * film width/height are set when --width/--height are given,
  * every <sampler> gets sample_count = --spp,
  * -D name=value sets (or adds) <default name=... value=...>,
  * --max-depth sets max_depth on every <integrator>.
Both renderers read the identical temporary file. caustic is invoked as
    CAUSTIC render TMP.xml -o OUT.exr --spp N --seed K
and Mitsuba as mi.load_file(TMP.xml); mi.render(scene, spp=N, seed=K).

Statistics (compare)
--------------------
Per pixel and channel, Welch z = (mean_a - mean_b) / sqrt(var_a/n_a + var_b/n_b)
with the variances of the per-run values (ddof=1) over the runs; a pixel passes
when all channels have two-sided p >= alpha; pixels where both variances are
0 pass when the means agree to 1e-6 relative. Note: with only 8 runs per side
the variance estimates are noisy and the statistic is closer to a Student t
with ~14 degrees of freedom than to a normal, so even identical estimators
fail more often than alpha per channel (about 1 % of pixels at alpha=1e-3 with
8+8 runs on a glass Cornell box, vs <= 0.3 % asymptotically). The table
therefore also gives `t-pass%`: the same test with Student-t p-values and
Welch-Satterthwaite degrees of freedom, which is calibrated for few runs; the
exit status is 1 when a scene's t-pass rate is below --min-pass-rate (0.99).
Also reported: mean relative error of 8x8 block averages |a-b|/(b+eps) with
eps = 1e-2 * mean(b) (b = Mitsuba), the image means, a Welch z of the whole-
image mean over the runs (sensitive to small global energy biases), and the
wall time of each side. Mitsuba times exclude scene loading and, for the llvm
variant, a warm-up render (JIT compilation); caustic times are measured
externally around the subprocess (process start, scene load, BVH build and
EXR write included).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402
from common import log  # noqa: E402

PACKAGES = {"mitsuba": "mitsuba==3.9.*", "numpy": "numpy"}
LLVM_VARIANT = "llvm_ad_rgb"
SCALAR_VARIANT = "scalar_rgb"
# Upper bound on samples per mi.render call in JIT variants (a safety net for
# very large spp x resolution; 256x256x256 spp runs in ~120 MB RSS).
MAX_JIT_WAVEFRONT = 1 << 26

_PROBE = r"""
import mitsuba as mi
mi.set_variant("llvm_ad_rgb")
s = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 4},
    "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 8, "height": 8}},
    "shape": {"type": "sphere", "bsdf": {"type": "dielectric"}},
    "emitter": {"type": "constant"}})
import numpy as np
a = np.array(mi.render(s, spp=2))
print("probe-ok", float(a.mean()))
"""


# ----------------------------------------------------------------------------
# Variant selection (must run before `import mitsuba`)
# ----------------------------------------------------------------------------

def llvm_available() -> bool:
    """Set DRJIT_LIBLLVM_PATH and check, in a child process, that llvm_ad_rgb renders.

    A too-old libLLVM aborts the process (not catchable), hence the child.
    The positive result is cached in bench/.venv/llvm/.probe_ok.
    """
    lib = common.ensure_libllvm()
    if lib is None:
        return False
    os.environ["DRJIT_LIBLLVM_PATH"] = str(lib)
    import importlib.metadata as md
    key = f"{lib}|mitsuba {md.version('mitsuba')}"
    cache = common.LLVM_DIR / ".probe_ok"
    if cache.exists() and cache.read_text().strip() == key:
        return True
    log(f"probing {LLVM_VARIANT} with {common.rel(lib)}")
    try:
        r = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                           timeout=600)
    except subprocess.TimeoutExpired:
        log("llvm probe timed out")
        return False
    if r.returncode != 0 or "probe-ok" not in r.stdout:
        tail = (r.stderr or r.stdout).strip().splitlines()[-3:]
        log(f"llvm probe failed (rc={r.returncode}): {' | '.join(tail)}")
        return False
    if common.LLVM_DIR.exists():
        cache.write_text(key + "\n")
    return True


def choose_variant(requested: str) -> str:
    if requested == SCALAR_VARIANT:
        return SCALAR_VARIANT
    if llvm_available():
        return LLVM_VARIANT
    if requested == LLVM_VARIANT:
        raise SystemExit(f"{LLVM_VARIANT} requested but not usable (see messages above)")
    log(f"NOTE: {LLVM_VARIANT} unavailable, falling back to {SCALAR_VARIANT} (slower, same estimator)")
    return SCALAR_VARIANT


def import_mitsuba(variant: str, threads: int | None):
    import drjit as dr
    import mitsuba as mi
    mi.set_variant(variant)
    mi.set_log_level(mi.LogLevel.Warn)
    if threads:
        dr.set_thread_count(threads)
    return mi


# ----------------------------------------------------------------------------
# Scene preparation
# ----------------------------------------------------------------------------

def _set_named_child(parent: ET.Element, tag: str, name: str, value) -> None:
    for child in parent:
        if child.get("name") == name:
            child.set("value", str(value))
            return
    ET.SubElement(parent, tag, {"name": name, "value": str(value)})


def _parse_defines(defines: list[str] | None) -> dict[str, str]:
    out = {}
    for d in defines or []:
        if "=" not in d:
            raise SystemExit(f"-D expects name=value, got {d!r}")
        k, v = d.split("=", 1)
        out[k.strip()] = v.strip()
    return out


@contextmanager
def prepared_scene(src: Path, *, box: bool, width: int | None, height: int | None,
                   spp: int | None, max_depth: int | None, defines: dict[str, str]):
    """Yield the path of an edited temporary copy of `src` (see module doc)."""
    tree = ET.parse(src)
    root = tree.getroot()
    if root.tag != "scene":
        raise SystemExit(f"{src}: root element is <{root.tag}>, expected <scene>")
    # -D name=value: overwrite top-level defaults, or add them first.
    for name, value in defines.items():
        for d in root.findall("default"):
            if d.get("name") == name:
                d.set("value", value)
                break
        else:
            el = ET.Element("default", {"name": name, "value": value})
            el.tail = "\n    "
            root.insert(0, el)
    films = list(root.iter("film"))
    if not films:
        log(f"warning: {src.name} has no <film>; film overrides not applied")
    for film in films:
        if width is not None:
            _set_named_child(film, "integer", "width", width)
        if height is not None:
            _set_named_child(film, "integer", "height", height)
        if box:
            old = film.findall("rfilter")
            box_el = ET.Element("rfilter", {"type": "box"})
            if old:
                box_el.tail = old[0].tail
                film.insert(list(film).index(old[0]), box_el)
                for rf in old:
                    film.remove(rf)
            else:
                film.append(box_el)
    if spp is not None:
        for sampler in root.iter("sampler"):
            _set_named_child(sampler, "integer", "sample_count", spp)
    if max_depth is not None:
        for integ in root.iter("integrator"):
            _set_named_child(integ, "integer", "max_depth", max_depth)
    tmp = src.parent / f".{src.stem}.compare-{os.getpid()}.xml"
    tree.write(tmp, encoding="utf-8", xml_declaration=True)
    try:
        yield tmp
    finally:
        tmp.unlink(missing_ok=True)


# ----------------------------------------------------------------------------
# Rendering
# ----------------------------------------------------------------------------

def _split_passes(spp: int, pixels: int, jit: bool) -> int:
    """Smallest divisor p of spp with pixels*spp/p <= MAX_JIT_WAVEFRONT (1 for scalar)."""
    if not jit:
        return 1
    need = math.ceil(pixels * spp / MAX_JIT_WAVEFRONT)
    for p in range(max(1, need), spp + 1):
        if spp % p == 0:
            return p
    return spp


class MitsubaRenderer:
    def __init__(self, mi, xml: Path):
        self.mi = mi
        self.variant = mi.variant()
        self.jit = not self.variant.startswith("scalar")
        t0 = time.perf_counter()
        self.scene = mi.load_file(str(xml))
        self.load_s = time.perf_counter() - t0
        film = self.scene.sensors()[0].film()
        # The image is the film's crop window (the whole film without one).
        self.width, self.height = (int(v) for v in film.crop_size())
        self.warmup_s = 0.0

    def render(self, spp: int, seed: int):
        """Return ((H, W, 3) float32 image, seconds) for one run with seed `seed`."""
        import numpy as np
        mi = self.mi
        passes = _split_passes(spp, self.width * self.height, self.jit)
        t0 = time.perf_counter()
        acc = None
        for p in range(passes):
            img = np.array(mi.render(self.scene, spp=spp // passes, seed=seed * passes + p))
            img = img[..., :3].astype(np.float32)
            acc = img if acc is None else acc + img
        dt = time.perf_counter() - t0
        return acc / passes, dt

    def warmup(self, spp: int) -> None:
        """JIT variants compile on the first render: do one outside the timings."""
        if self.jit:
            _, self.warmup_s = self.render(spp, seed=1_000_003)


def read_exr_rgb(mi, path: Path):
    import numpy as np
    bmp = mi.Bitmap(str(path))
    if bmp.pixel_format() == mi.Bitmap.PixelFormat.MultiChannel:
        names = [f.name for f in bmp.struct_()]
        arr = np.array(bmp)
        try:
            idx = [names.index(c) for c in ("R", "G", "B")]
        except ValueError:
            raise RuntimeError(f"{path}: no R,G,B channels in {names}")
        return arr[..., idx].astype(np.float32)
    bmp = bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, srgb_gamma=False)
    return np.array(bmp).astype(np.float32)


def write_exr(mi, path: Path, arr) -> None:
    import numpy as np
    mi.Bitmap(np.ascontiguousarray(arr, dtype=np.float32)).write(str(path))


def caustic_env(threads: int | None) -> dict:
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    return env


def render_caustic(mi, binary: Path, xml: Path, spp: int, seed: int, workdir: Path,
                   threads: int | None, extra: list[str] | None = None):
    out = workdir / f"caustic_{seed}.exr"
    cmd = [str(binary), "render", str(xml), "-o", str(out), "--spp", str(spp), "--seed", str(seed)]
    if threads:
        cmd += ["--threads", str(threads)]
    cmd += extra or []
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=caustic_env(threads))
    dt = time.perf_counter() - t0
    if r.returncode != 0 or not out.exists():
        msg = (r.stderr or r.stdout).strip()[-2000:]
        why = "no output file" if r.returncode == 0 else f"rc={r.returncode}"
        raise RuntimeError(f"caustic failed ({why}): {' '.join(cmd)}\n{msg}")
    img = read_exr_rgb(mi, out)
    out.unlink(missing_ok=True)
    tail = (r.stdout.strip() or r.stderr.strip()).splitlines()
    return img, dt, (tail[-1] if tail else "")


# ----------------------------------------------------------------------------
# Statistics
# ----------------------------------------------------------------------------

def z_critical(alpha: float) -> float:
    """|z| above which a two-sided normal test rejects at level alpha."""
    lo, hi = 0.0, 40.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if math.erfc(mid / math.sqrt(2.0)) > alpha:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _betacf(a, b, x, iters: int = 300):
    """Continued fraction of the regularised incomplete beta (modified Lentz), vectorised."""
    import numpy as np
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c = np.ones_like(x)
    d = 1.0 - qab * x / qap
    d = np.where(np.abs(d) < tiny, tiny, d)
    d = 1.0 / d
    h = d.copy()
    for m in range(1, iters + 1):
        m2 = 2 * m
        for aa in (m * (b - m) * x / ((qam + m2) * (a + m2)),
                   -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))):
            d = 1.0 + aa * d
            d = np.where(np.abs(d) < tiny, tiny, d)
            c = 1.0 + aa / c
            c = np.where(np.abs(c) < tiny, tiny, c)
            d = 1.0 / d
            h = h * d * c
    return h


def betainc_reg(a, b, x):
    """Regularised incomplete beta I_x(a, b) for arrays a, b, x (0 <= x <= 1)."""
    import numpy as np
    a, b, x = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (a, b, x)))
    lg = np.vectorize(math.lgamma)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = np.clip(x, 1e-300, 1.0 - 1e-16)
        front = np.exp(lg(a + b) - lg(a) - lg(b) + a * np.log(xc) + b * np.log1p(-xc))
        direct = x < (a + 1.0) / (a + b + 2.0)
        out = np.where(direct, front * _betacf(a, b, xc) / a,
                       1.0 - front * _betacf(b, a, 1.0 - xc) / b)
    out = np.where(x <= 0, 0.0, np.where(x >= 1, 1.0, out))
    return out


def welch_t_pvalue(t, va, na, vb, nb):
    """Two-sided p of Welch's t with Welch-Satterthwaite degrees of freedom."""
    import numpy as np
    with np.errstate(divide="ignore", invalid="ignore"):
        qa, qb = va / na, vb / nb
        df = (qa + qb) ** 2 / (qa * qa / (na - 1) + qb * qb / (nb - 1))
        df = np.where(np.isfinite(df) & (df > 0), df, float(min(na, nb) - 1))
        x = df / (df + t * t)
    return betainc_reg(df / 2.0, 0.5, np.where(np.isfinite(x), x, 0.0))


def block_means(img, b: int = 8):
    h, w = (img.shape[0] // b) * b, (img.shape[1] // b) * b
    if h == 0 or w == 0:
        return img.reshape(1, 1, *img.shape[2:]).mean(axis=(0, 1), keepdims=True)
    c = img[:h, :w]
    return c.reshape(h // b, b, w // b, b, -1).mean(axis=(1, 3))


def compare_stats(a, b, alpha: float) -> dict:
    """a: caustic runs (R_a, H, W, 3), b: Mitsuba runs (R_b, H, W, 3)."""
    import numpy as np
    a = a.astype(np.float64)
    b = b.astype(np.float64)
    na, nb = a.shape[0], b.shape[0]
    ma, mb = a.mean(0), b.mean(0)
    va, vb = a.var(0, ddof=1), b.var(0, ddof=1)
    se2 = va / na + vb / nb
    zc = z_critical(alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (ma - mb) / np.sqrt(se2)
        ok = np.abs(z) <= zc
    zero = se2 == 0
    ok[zero] = (np.abs(ma - mb) <= 1e-6 * np.maximum(np.abs(ma), np.abs(mb)))[zero]
    finite = np.isfinite(a).all(0) & np.isfinite(b).all(0)
    ok &= finite
    pixel_ok = ok.all(axis=-1)
    # Same test with Student-t p-values (Welch-Satterthwaite df): calibrated for few runs.
    p_t = welch_t_pvalue(np.where(np.isfinite(z), z, 0.0), va, na, vb, nb)
    ok_t = p_t >= alpha
    ok_t[zero] = ok[zero]
    ok_t &= finite
    pixel_ok_t = ok_t.all(axis=-1)
    eps = 1e-2 * float(mb.mean())
    ba, bb = block_means(ma), block_means(mb)
    block_rel = float(np.mean(np.abs(ba - bb) / (bb + eps))) if eps > 0 else float("nan")
    # Whole-image mean as a single Welch test over the runs.
    ia, ib = a.mean(axis=(1, 2, 3)), b.mean(axis=(1, 2, 3))
    ise2 = ia.var(ddof=1) / na + ib.var(ddof=1) / nb
    img_z = float((ia.mean() - ib.mean()) / math.sqrt(ise2)) if ise2 > 0 else 0.0
    zz = np.where(np.isfinite(z), z, 0.0)
    return {
        "pixels": int(pixel_ok.size),
        "pass_rate": float(pixel_ok.mean()),
        "failed_pixels": int((~pixel_ok).sum()),
        "t_pass_rate": float(pixel_ok_t.mean()),
        "nonfinite_pixels": int((~finite.all(-1)).sum()),
        "max_abs_z": float(np.abs(zz).max()),
        "block8_mean_rel_err": block_rel,
        "mean_caustic": [float(x) for x in ma.mean(axis=(0, 1))],
        "mean_mitsuba": [float(x) for x in mb.mean(axis=(0, 1))],
        "mean_caustic_all": float(ma.mean()),
        "mean_mitsuba_all": float(mb.mean()),
        "image_mean_z": img_z,
        "alpha": alpha,
        "z_critical": zc,
        "_z": z,
        "_ma": ma,
        "_mb": mb,
    }


# ----------------------------------------------------------------------------
# Subcommands
# ----------------------------------------------------------------------------

def cmd_compare(args) -> int:
    import numpy as np
    if args.runs < 8:
        raise SystemExit("--runs must be >= 8")
    variant = choose_variant(args.variant)
    mi = import_mitsuba(variant, args.threads)
    binary = common.ensure_caustic_binary(args.caustic)
    if binary is None:
        raise SystemExit("caustic binary not found (pass --caustic PATH or build caustic-cli)")
    defines = _parse_defines(args.define)
    seeds = [args.seed_base + k for k in range(args.runs)]
    results = []
    for scene_path in args.scenes:
        src = Path(scene_path).resolve()
        name = src.stem
        log(f"{name}: preparing scene")
        with prepared_scene(src, box=True, width=args.width, height=args.height, spp=args.spp,
                            max_depth=args.max_depth, defines=defines) as xml, \
                tempfile.TemporaryDirectory(prefix="caustic-compare-") as work:
            r = MitsubaRenderer(mi, xml)
            r.warmup(args.spp)
            m_imgs, m_times = [], []
            for s in seeds:
                img, dt = r.render(args.spp, s)
                m_imgs.append(img)
                m_times.append(dt)
            log(f"{name}: mitsuba {variant} {r.width}x{r.height} {args.runs}x{args.spp} spp "
                f"in {sum(m_times):.2f} s")
            c_imgs, c_times, c_line = [], [], ""
            for s in seeds:
                try:
                    img, dt, c_line = render_caustic(mi, binary, xml, args.spp, s, Path(work),
                                                     args.threads, args.caustic_arg)
                except RuntimeError as e:
                    raise SystemExit(str(e))
                c_imgs.append(img)
                c_times.append(dt)
            log(f"{name}: caustic {args.runs}x{args.spp} spp in {sum(c_times):.2f} s")
        A, B = np.stack(c_imgs), np.stack(m_imgs)
        if A.shape != B.shape:
            raise SystemExit(f"{name}: image shapes differ: caustic {A.shape[1:]} "
                             f"vs mitsuba {B.shape[1:]}")
        st = compare_stats(A, B, args.alpha)
        if args.save_images:
            d = Path(args.save_images)
            d.mkdir(parents=True, exist_ok=True)
            write_exr(mi, d / f"{name}.caustic.exr", st["_ma"])
            write_exr(mi, d / f"{name}.mitsuba.exr", st["_mb"])
            write_exr(mi, d / f"{name}.z.exr", np.nan_to_num(st["_z"]))
        samples = r.width * r.height * args.spp * args.runs
        res = {k: v for k, v in st.items() if not k.startswith("_")}
        res.update({
            "scene": common.rel(src), "variant": variant, "width": r.width, "height": r.height,
            "spp": args.spp, "runs": args.runs, "seeds": seeds,
            "time_caustic_s": sum(c_times), "time_mitsuba_s": sum(m_times),
            "mitsuba_load_s": r.load_s, "mitsuba_warmup_s": r.warmup_s,
            "caustic_samples_per_s": samples / sum(c_times),
            "mitsuba_samples_per_s": samples / sum(m_times),
            "caustic_last_line": c_line,
        })
        results.append(res)
    print_compare_table(results)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        log(f"wrote {args.json}")
    return 0 if all(r["t_pass_rate"] >= args.min_pass_rate for r in results) else 1


def print_compare_table(results) -> None:
    hdr = (f"{'scene':<28} {'res':>9} {'spp':>5} {'runs':>4} {'pass%':>7} {'fail':>5} {'t-pass%':>7} "
           f"{'blk8 rel':>8} {'mean caustic':>12} {'mean mitsuba':>12} {'img z':>6} "
           f"{'t caustic':>9} {'t mitsuba':>9}  variant")
    print(hdr)
    print("-" * len(hdr))
    for r in results:
        print(f"{Path(r['scene']).name:<28} {r['width']:>4}x{r['height']:<4} {r['spp']:>5} "
              f"{r['runs']:>4} {100 * r['pass_rate']:>7.2f} {r['failed_pixels']:>5} "
              f"{100 * r['t_pass_rate']:>7.2f} "
              f"{r['block8_mean_rel_err']:>8.4f} {r['mean_caustic_all']:>12.5g} "
              f"{r['mean_mitsuba_all']:>12.5g} {r['image_mean_z']:>6.2f} "
              f"{r['time_caustic_s']:>8.2f}s {r['time_mitsuba_s']:>8.2f}s  {r['variant']}")
    print(f"(pass% = pixels whose 3 channels all pass a two-sided Welch z-test at alpha="
          f"{results[0]['alpha'] if results else ''}; t-pass% = same with Student-t p-values "
          f"(Welch-Satterthwaite df), the calibrated number for few runs; blk8 rel = mean |c-m|/(m+eps) of 8x8 "
          f"block means; img z = Welch z of the whole-image mean; times summed over runs, "
          f"Mitsuba without scene load/JIT warm-up, caustic whole process)")


def cmd_reference(args) -> int:
    import numpy as np
    if args.runs < 2:
        raise SystemExit("--runs must be >= 2 to estimate a variance")
    variant = choose_variant(args.variant)
    mi = import_mitsuba(variant, args.threads)
    src = Path(args.scene).resolve()
    name = args.name or src.stem
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    defines = _parse_defines(args.define)
    seeds = [args.seed_base + k for k in range(args.runs)]
    with prepared_scene(src, box=True, width=args.width, height=args.height, spp=args.spp,
                        max_depth=args.max_depth, defines=defines) as xml:
        r = MitsubaRenderer(mi, xml)
        r.warmup(args.spp)
        imgs, t = [], 0.0
        for s in seeds:
            img, dt = r.render(args.spp, s)
            imgs.append(img)
            t += dt
    R = np.stack(imgs).astype(np.float64)
    mean = R.mean(0).astype(np.float32)
    var_of_mean = (R.var(0, ddof=1) / args.runs).astype(np.float32)
    write_exr(mi, out / f"{name}.ref.exr", mean)
    write_exr(mi, out / f"{name}.var.exr", var_of_mean)
    meta = {
        "scene": common.rel(src), "spp": args.spp, "runs": args.runs,
        "width": r.width, "height": r.height, "variant": variant,
        "mitsuba_version": mi.__version__, "rfilter": "box", "seeds": seeds,
        "defines": defines, "max_depth_override": args.max_depth,
        "var_is": "sample variance over runs (ddof=1) divided by runs = variance of the mean",
        **({"protocol": args.protocol} if args.protocol else {}),
        "mean_rgb": [float(x) for x in mean.reshape(-1, 3).mean(0)],
        "render_seconds": round(t, 3),
    }
    (out / f"{name}.json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"{name}: {r.width}x{r.height}, {args.runs} runs x {args.spp} spp with {variant} "
          f"in {t:.2f} s; mean {meta['mean_rgb']}; wrote {common.rel(out / (name + '.ref.exr'))}, "
          f".var.exr, .json")
    return 0


def cmd_bench(args) -> int:
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    if LLVM_VARIANT in variants and not llvm_available():
        log(f"NOTE: {LLVM_VARIANT} unavailable on this machine; benchmarking without it")
        variants.remove(LLVM_VARIANT)
    if not variants:
        raise SystemExit("no usable Mitsuba variant")
    defines = _parse_defines(args.define)
    src = Path(args.scene).resolve()
    rows = []
    mi = None
    with prepared_scene(src, box=args.box, width=args.width, height=args.height, spp=args.spp,
                        max_depth=args.max_depth, defines=defines) as xml, \
            tempfile.TemporaryDirectory(prefix="caustic-bench-") as work:
        for v in variants:
            mi = import_mitsuba(v, args.threads)
            r = MitsubaRenderer(mi, xml)
            r.warmup(args.spp)
            times = [r.render(args.spp, seed=k)[1] for k in range(args.repeat)]
            best = min(times)
            n = r.width * r.height * args.spp
            rows.append({"side": f"mitsuba {v}", "seconds": best, "load_s": r.load_s,
                         "warmup_s": r.warmup_s, "samples": n, "samples_per_s": n / best})
            log(f"mitsuba {v}: {best:.3f} s (load {r.load_s:.2f} s, warm-up {r.warmup_s:.2f} s)")
        binary = common.ensure_caustic_binary(args.caustic)
        if binary is None:
            log("caustic binary not found: printing Mitsuba numbers only")
        else:
            times, line = [], ""
            try:
                for k in range(args.repeat):
                    _, dt, line = render_caustic(mi, binary, xml, args.spp, k, Path(work),
                                                 args.threads, args.caustic_arg)
                    times.append(dt)
            except RuntimeError as e:
                log(f"{e}\nprinting Mitsuba numbers only")
            if times:
                best = min(times)
                n = rows[0]["samples"]
                rows.append({"side": "caustic", "seconds": best, "samples": n,
                             "samples_per_s": n / best, "caustic_last_line": line})
    print(f"scene {common.rel(src)}  {r.width}x{r.height}  spp {args.spp}  "
          f"best of {args.repeat}  threads {args.threads or 'all'}")
    print(f"{'side':<22} {'seconds':>9} {'Msamples/s':>11} {'caustic/this':>13}")
    c = next((x for x in rows if x["side"] == "caustic"), None)
    for x in rows:
        ratio = f"{c['samples_per_s'] / x['samples_per_s']:.3f}" if c else "-"
        extra = (f"  (+ load {x['load_s']:.2f} s, JIT warm-up {x['warmup_s']:.2f} s excluded)"
                 if "load_s" in x else "  (wall time of the whole process, measured externally)")
        print(f"{x['side']:<22} {x['seconds']:>9.3f} {x['samples_per_s'] / 1e6:>11.3f} "
              f"{ratio:>13}{extra}")
    if c and c.get("caustic_last_line"):
        print(f"caustic says: {c['caustic_last_line']}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)

    def common_opts(sp, variant=True):
        sp.add_argument("--spp", type=int, required=True, help="samples per pixel per run")
        sp.add_argument("--width", type=int, help="override film width")
        sp.add_argument("--height", type=int, help="override film height")
        sp.add_argument("--max-depth", type=int, help="override max_depth of every integrator")
        sp.add_argument("-D", "--define", action="append", metavar="NAME=VALUE",
                        help="set/add a <default> of the scene (repeatable)")
        sp.add_argument("--threads", type=int,
                        help="thread count for Mitsuba (dr.set_thread_count) and caustic "
                             "(--threads N, RAYON_NUM_THREADS); default: all cores")
        if variant:
            sp.add_argument("--variant", default="auto",
                            choices=["auto", LLVM_VARIANT, SCALAR_VARIANT])

    c = sub.add_parser("compare", help="z-test caustic against Mitsuba 3")
    c.add_argument("scenes", nargs="+")
    common_opts(c)
    c.add_argument("--runs", type=int, default=8, help="independent runs per side (>= 8)")
    c.add_argument("--caustic", help="caustic binary (default target/release/caustic)")
    c.add_argument("--caustic-arg", action="append", metavar="ARG",
                   help="extra argument for `caustic render` (repeatable, e.g. --caustic-arg=-q)")
    c.add_argument("--alpha", type=float, default=1e-3)
    c.add_argument("--seed-base", type=int, default=0)
    c.add_argument("--json", help="write results as JSON")
    c.add_argument("--save-images", metavar="DIR", help="write mean images and z map as EXR")
    c.add_argument("--min-pass-rate", type=float, default=0.99,
                   help="exit status 1 if a scene's t-test pass rate is below this")
    c.set_defaults(func=cmd_compare)

    r = sub.add_parser("reference", help="render a Mitsuba 3 reference (mean + variance)")
    r.add_argument("scene")
    common_opts(r)
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--runs", type=int, default=32)
    r.add_argument("--name", help="output base name (default: scene file stem)")
    r.add_argument("--protocol", choices=["mitsuba"],
                   help="judge with Mitsuba 3's render-test protocol (tests/mitsuba_reference.rs)")
    r.add_argument("--seed-base", type=int, default=0)
    r.set_defaults(func=cmd_reference)

    b = sub.add_parser("bench", help="time Mitsuba 3 (scalar, llvm) and caustic")
    b.add_argument("scene")
    common_opts(b, variant=False)
    b.add_argument("--variants", default=f"{SCALAR_VARIANT},{LLVM_VARIANT}")
    b.add_argument("--caustic", help="caustic binary (default target/release/caustic)")
    b.add_argument("--caustic-arg", action="append", metavar="ARG",
                   help="extra argument for `caustic render` (repeatable, e.g. --caustic-arg=-q)")
    b.add_argument("--repeat", type=int, default=1, help="report the best of N timed renders")
    b.add_argument("--box", action="store_true", help="also force a box rfilter")
    b.add_argument("--json", help="write results as JSON")
    b.set_defaults(func=cmd_bench)
    return p


def main() -> int:
    common.ensure_venv_and_reexec(__file__)
    args = build_parser().parse_args()
    common.ensure_packages(PACKAGES)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
