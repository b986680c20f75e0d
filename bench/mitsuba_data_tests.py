"""caustic against Mitsuba 3's own render tests (mitsuba-data, tests/scenes), by their protocol.

    bench/.venv/bin/python bench/mitsuba_data_tests.py MITSUBA_DATA/tests/scenes [CAUSTIC_BINARY [PATTERN...]]

PATTERNs (substrings of the scene file's path, e.g. `participating_media` or
`homo_dielectric`) select scenes; without them every scene runs.

For every test_*.xml with an RGB reference (refs/*_ref_rgb.exr and its _var), renders caustic
at Mitsuba's budget (2e6 samples / pixels, seed 0) and applies Mitsuba's test: per pixel and
channel in XYZ, z = |x - ref| * sqrt(spp / max(var, 1e-4)), Sidak-corrected alpha = 1 %,
passing when >= 99.75 % of pixel-channels pass (src/render/tests/test_renders.py). Prints
one line per scene: PASS/FAIL, the pass fraction and the image means (Y). The scenes come
from github:mitsuba-renderer/mitsuba-data (fetch it; export tests/ and common/).
"""
import sys, os, subprocess, glob, numpy as np, math
import mitsuba as mi
mi.set_variant('scalar_rgb')
root = sys.argv[1]
caustic = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), '..', 'target', 'release', 'caustic')
caustic = os.path.abspath(caustic)
patterns = sys.argv[3:]
def xyz(bmp):
    return np.array(bmp.convert(mi.Bitmap.PixelFormat.XYZ, mi.Struct.Type.Float32, False), copy=True)
for f in sorted(glob.glob(root + '/**/test_*.xml', recursive=True)):
    if patterns and not any(p in f for p in patterns):
        continue
    d, b = os.path.dirname(f), os.path.basename(f)
    stem = os.path.splitext(b)[0].rsplit('_', 1)[0]
    ref = os.path.join(d, 'refs', stem + '_ref_rgb.exr')
    var = ref.replace('.exr', '_var.exr')
    if not (os.path.exists(ref) and os.path.exists(var)):
        print(f'{b}: no rgb reference'); continue
    rb = mi.Bitmap(ref); ref_img = xyz(rb); var_img = xyz(mi.Bitmap(var))
    px = rb.size()[0] * rb.size()[1]
    spp = int(2e6) // px
    out = os.path.abspath('mitsuba_data_test.exr')
    r = subprocess.run([caustic, 'render', b, '-D', f'spp={spp}', '--spp', str(spp), '--seed', '0', '-q', '-o', out], cwd=d, capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        print(f'{b}: {r.stderr.strip().splitlines()[-1][:140]}'); continue
    bm = mi.Bitmap(out)
    parts = dict(bm.split())
    img_b = parts.get('<root>', bm)
    img = xyz(img_b)[..., :3]
    ref_img = ref_img[..., :3]; var_img = np.maximum(var_img[..., :3], 1e-4)
    z = np.abs(img - ref_img) * np.sqrt(spp / var_img)
    p = np.array([math.erfc(v / math.sqrt(2)) for v in z.flatten()]).reshape(z.shape)
    alpha = 1 - (1 - 0.01) ** (1 / px)
    frac = np.count_nonzero(p > alpha) / 3 / px
    mean_c, mean_r = img.mean(), ref_img.mean()
    print(f'{b}: {"PASS" if frac >= 0.9975 else "FAIL"} {100*frac:.2f}% (spp {spp}); mean Y {img[...,1].mean():.5f} vs ref {ref_img[...,1].mean():.5f} ({100*(img[...,1].mean()/max(ref_img[...,1].mean(),1e-12)-1):+.2f}%)', flush=True)
