"""Shared helpers for the peer-comparison scripts in bench/.

Nothing here needs third-party packages at import time, so the scripts can
import it from the system Python before re-executing themselves inside the
benchmark virtual environment (bench/.venv).

Layout (all relative to the repository root = parent of bench/):
    bench/.venv/                  virtual environment (git-ignored)
    bench/.venv/llvm/             Debian libLLVM 19 unpacked for Dr.Jit's LLVM backend
    target/release/caustic        the renderer CLI
    target/release/examples/      Rust example binaries (e.g. raycast)
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

BENCH_DIR = Path(__file__).resolve().parent
REPO_ROOT = BENCH_DIR.parent
VENV_DIR = BENCH_DIR / ".venv"
LLVM_DIR = VENV_DIR / "llvm"
REQUIREMENTS = BENCH_DIR / "requirements.txt"

# Marker put into the environment when we re-exec, to avoid exec loops.
_REEXEC_MARK = "CAUSTIC_BENCH_IN_VENV"


def log(msg: str) -> None:
    """Progress messages go to stderr so stdout stays machine-readable."""
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


def venv_python() -> Path:
    return VENV_DIR / "bin" / "python"


def in_venv() -> bool:
    try:
        return Path(sys.prefix).resolve() == VENV_DIR.resolve()
    except OSError:
        return False


def ensure_venv_and_reexec(script: str | os.PathLike) -> None:
    """Create bench/.venv if missing and re-exec `script` with its interpreter.

    Returns normally only when already running inside bench/.venv.
    """
    if in_venv():
        return
    if os.environ.get(_REEXEC_MARK):
        log(f"warning: re-exec did not land in {VENV_DIR}; continuing with {sys.executable}")
        return
    if not venv_python().exists():
        log(f"creating virtual environment {VENV_DIR.relative_to(REPO_ROOT)}")
        subprocess.check_call([sys.executable, "-m", "venv", str(VENV_DIR)])
    env = dict(os.environ)
    env[_REEXEC_MARK] = "1"
    py = str(venv_python())
    os.execve(py, [py, str(script), *sys.argv[1:]], env)


def ensure_packages(requirements: dict[str, str]) -> None:
    """pip-install the missing ones of {import_name: pip_spec} into the running venv."""
    import importlib.util

    missing = [spec for mod, spec in requirements.items() if importlib.util.find_spec(mod) is None]
    if not missing:
        return
    if not in_venv():
        raise SystemExit(
            f"missing Python packages {missing}; run inside {VENV_DIR} or install them yourself"
        )
    log(f"pip install {' '.join(missing)}")
    subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", *missing])
    importlib.invalidate_caches()


# ----------------------------------------------------------------------------
# libLLVM for Dr.Jit's LLVM backend (llvm_ad_rgb)
# ----------------------------------------------------------------------------

def find_libllvm() -> Path | None:
    hits = sorted(glob.glob(str(LLVM_DIR / "usr/lib/*/libLLVM.so.*")))
    hits += sorted(glob.glob(str(LLVM_DIR / "usr/lib/*/libLLVM-*.so")))
    return Path(hits[0]) if hits else None


def ensure_libllvm(package: str = "libllvm19") -> Path | None:
    """Return the path of a libLLVM >= 16 usable by Dr.Jit, fetching it if needed.

    Honours an existing DRJIT_LIBLLVM_PATH. Otherwise unpacks Debian's
    `package` (without installing it) into bench/.venv/llvm via
    `apt-get download` + `dpkg -x`. Returns None (with a message) on failure.
    """
    env_path = os.environ.get("DRJIT_LIBLLVM_PATH")
    if env_path and Path(env_path).exists():
        return Path(env_path)
    lib = find_libllvm()
    if lib:
        return lib
    if not (shutil.which("apt-get") and shutil.which("dpkg")):
        log("apt-get/dpkg not available: cannot fetch libLLVM for the llvm variant")
        return None
    log(f"fetching {package} (apt-get download + dpkg -x into {LLVM_DIR.relative_to(REPO_ROOT)})")
    try:
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run(["apt-get", "download", package], cwd=tmp, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            debs = glob.glob(os.path.join(tmp, "*.deb"))
            if not debs:
                raise RuntimeError("apt-get download produced no .deb")
            LLVM_DIR.mkdir(parents=True, exist_ok=True)
            subprocess.run(["dpkg", "-x", debs[0], str(LLVM_DIR)], check=True)
    except (subprocess.CalledProcessError, RuntimeError, OSError) as e:
        err = getattr(e, "stderr", b"") or b""
        log(f"could not fetch {package}: {e} {err.decode(errors='replace').strip()}")
        return None
    return find_libllvm()


# ----------------------------------------------------------------------------
# caustic binaries
# ----------------------------------------------------------------------------

def default_caustic_binary() -> Path:
    return REPO_ROOT / "target" / "release" / "caustic"


def ensure_caustic_binary(path: str | os.PathLike | None, build: bool = True) -> Path | None:
    """Resolve the caustic CLI; build it with cargo if the default one is missing."""
    if path:
        p = Path(path)
        return p if p.exists() else None
    p = default_caustic_binary()
    if not p.exists() and build:
        log("target/release/caustic missing: cargo build --release -p caustic-cli")
        r = subprocess.run(["cargo", "build", "--release", "-p", "caustic-cli"], cwd=REPO_ROOT)
        if r.returncode != 0:
            log("cargo build failed")
            return None
    return p if p.exists() else None


# The progressive integrators print passes instead of spp (and write a checkpoint beside the
# first output); see end_status and the final eprintln's in crates/caustic-cli/src/main.rs.
PROGRESSIVE_INTEGRATORS = ("ppm", "sppm", "pppm")

_FINAL_SPP = re.compile(
    r"^caustic: (?P<status>[^:\n]+): (?P<spp>\d+) spp"
    r"(?: \+ a partial pass over (?P<partial>[0-9.]+) % of the pixels)? in (?P<elapsed>[0-9.]+)s "
    r"\((?P<msps>[0-9.eE+-]+|inf|NaN) M samples/s\)",
    re.M,
)
_FINAL_PASSES = re.compile(
    r"^caustic: (?P<status>[^:\n]+): (?P<passes>\d+) passes \((?P<this_run>\d+) this run\) in "
    r"(?P<elapsed>[0-9.]+)s, (?P<photons>.+?) photons, mean radius (?P<radius>\S+), wrote",
    re.M,
)


def parse_final_line(stderr: str) -> dict | None:
    """The last status line of `caustic render` as a dict, or None when there is none.

    Keys: status ("time budget reached", "done", "interrupted"), elapsed_s (caustic's own
    render time), spp and msamples_per_s (None for the progressive integrators), passes,
    photons (as printed, e.g. "200.0k") and mean_radius (None for the others).
    """
    hits = [m for rx in (_FINAL_SPP, _FINAL_PASSES) for m in rx.finditer(stderr)]
    if not hits:
        return None
    m = max(hits, key=lambda x: x.start())
    d = m.groupdict()
    progressive = "passes" in d
    return {
        "status": d["status"],
        "elapsed_s": float(d["elapsed"]),
        "spp": None if progressive else int(d["spp"]),
        # A time budget that cut a pass: the share of the pixels it finished (None otherwise).
        "partial_pass": float(d["partial"]) if not progressive and d.get("partial") else None,
        "msamples_per_s": None if progressive else float(d["msps"]),
        "passes": int(d["passes"]) if progressive else None,
        "photons": d["photons"] if progressive else None,
        "mean_radius": float(d["radius"]) if progressive else None,
    }


@dataclass
class Render:
    """One `caustic render` process: its command, exit status, wall time and stderr."""

    cmd: list[str]
    returncode: int
    wall_s: float
    stderr: str
    final: dict | None

    @property
    def spp(self) -> int | None:
        """Samples per pixel as caustic reports them; passes for the progressive integrators."""
        if not self.final:
            return None
        return self.final["spp"] if self.final["spp"] is not None else self.final["passes"]

    def check(self) -> None:
        if self.returncode != 0:
            raise subprocess.CalledProcessError(self.returncode, self.cmd, stderr=self.stderr)


def render_caustic(binary: str | os.PathLike, scene: str | None, res: int, seconds: float, integrator: str,
                   seed: int, out: str | os.PathLike, threads: int | None = None) -> Render:
    """Runs `caustic render` for a `seconds` budget (whole process timed from outside).
    `integrator` may carry parameters: `photonmapper:volume_estimate=raymarch,step_size=0.05`
    (each passed as `-P NAME=VALUE`).

    Does not raise on failure: look at .returncode, or call .check().
    """
    integrator, _, params = integrator.partition(":")
    cmd = [str(binary), "render"]
    if scene:
        cmd.append(str(scene))
    cmd += ["-D", f"res={res}", "--time", str(seconds), "--integrator", integrator, "--seed", str(seed),
            "--quiet", "-o", str(out)]
    for p in filter(None, params.split(",")):
        cmd += ["-P", p]
    if threads:
        cmd += ["--threads", str(threads)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    return Render(cmd, proc.returncode, wall, proc.stderr, parse_final_line(proc.stderr))


def rel(p: str | os.PathLike) -> str:
    """Path relative to the repository root when possible (for printing)."""
    try:
        return str(Path(p).resolve().relative_to(REPO_ROOT))
    except ValueError:
        return str(p)
