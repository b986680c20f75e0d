"""Mitsuba 3 against its own committed reference, by the Mitsuba-reference tests' protocol.

    bench/.venv/bin/python bench/mitsuba_protocol_null.py STEM [--spp 1953] [--seeds 1,2,3] [CAUSTIC.exr ...]

Renders scenes/reference/STEM.xml with Mitsuba 3 (llvm_ad_rgb, box filter, the reference's
-D res) at the test's sample count for fresh seeds and applies the protocol of
crates/caustic/tests/mitsuba_reference.rs to each render against
crates/caustic/tests/reference/STEM.{ref,var}.exr: per pixel-channel
z = |x - ref| * sqrt(spp / max(var_per_sample, 1e-4)), Sidak alpha = 1 %, pass at >= 99.75 %.
That is the protocol's null distribution: where Mitsuba's own renders fail it as often as
caustic's, the reference (its per-sample variance, from spp x runs samples) misses a heavy
tail of the scene, and the failures say nothing about caustic. Caustic renders given as EXR
files (same spp) are judged the same way, and a map of the failing pixels of both is printed.
"""
import argparse, json, math, sys
from pathlib import Path
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mitsuba_compare as mc  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("stem")
ap.add_argument("--spp", type=int, default=1953)
ap.add_argument("--seeds", default="100001,100002,100003")
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("caustic", nargs="*")
args = ap.parse_intermixed_args()
repo = Path(__file__).resolve().parent.parent
refdir = repo / "crates/caustic/tests/reference"
meta = json.loads((refdir / f"{args.stem}.json").read_text())
ref_samples = meta["spp"] * meta["runs"]
mc.llvm_available()
mi = mc.import_mitsuba(mc.LLVM_VARIANT, args.threads)


def read(p):
    return np.array(mi.Bitmap(str(p))).astype(np.float64)[..., :3]


ref = read(refdir / f"{args.stem}.ref.exr")
var = read(refdir / f"{args.stem}.var.exr") * ref_samples
alpha = 1 - (1 - 0.01) ** (1 / ref.size)
erfc = np.vectorize(lambda t: math.erfc(t / math.sqrt(2)))


def failing(img):
    z = np.abs(img - ref) * np.sqrt(args.spp / np.maximum(var, 1e-4))
    return erfc(z) <= alpha


maps = {"mitsuba": np.zeros(ref.shape[:2]), "caustic": np.zeros(ref.shape[:2])}
with mc.prepared_scene(repo / meta["scene"], box=True, width=None, height=None, spp=None, max_depth=None,
                       defines=meta.get("defines", {})) as xml:
    r = mc.MitsubaRenderer(mi, xml)
    for s in [int(s) for s in args.seeds.split(",") if s]:
        img, dt = r.render(args.spp, seed=s)
        bad = failing(img.astype(np.float64))
        maps["mitsuba"] += bad.sum(2)
        print(f"mitsuba seed {s}: {100 * (1 - bad.mean()):.2f} % of pixel-channels pass ({bad.sum()} fail; {dt:.1f} s)")
for p in args.caustic:
    bad = failing(read(p))
    maps["caustic"] += bad.sum(2)
    print(f"{p}: {100 * (1 - bad.mean()):.2f} % of pixel-channels pass ({bad.sum()} fail)")
print("failing pixels (count per pixel): mitsuba | caustic")
for y in range(ref.shape[0]):
    row = [''.join('.' if m[y, x] == 0 else str(int(min(m[y, x], 9))) for x in range(ref.shape[1])) for m in maps.values()]
    print("  ".join(row))
