#!/usr/bin/env python3
"""Where an image's error against a reference sits: RMSE, the image mean's relative error per
channel, the share of the squared error in each 8×8 block (percent) and each block's signed
relative bias (percent). Pixels that see the light directly (reference > 1.5) are left out, as
in bench/equal_time.py.

Usage
-----
  python3 bench/error_map.py REF.pfm IMAGE.pfm [IMAGE.pfm ...] [--block 8]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402


def main() -> int:
    common.ensure_venv_and_reexec(__file__)
    common.ensure_packages({"numpy": "numpy"})
    import numpy as np

    from equal_time import read_pfm

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("reference", type=Path)
    ap.add_argument("images", type=Path, nargs="+")
    ap.add_argument("--block", type=int, default=8)
    args = ap.parse_args()

    ref = read_pfm(args.reference)
    mask = ref.mean(2) < 1.5
    h, w = mask.shape
    b = args.block
    if h % b or w % b:
        raise SystemExit(f"image size {w}x{h} is not a multiple of the block size {b}")
    for path in args.images:
        img = read_pfm(path)
        if img.shape != ref.shape:
            raise SystemExit(f"{path}: shape {img.shape} differs from the reference {ref.shape}")
        sq = ((img - ref) ** 2).mean(2) * mask
        rmse = float(np.sqrt(sq.sum() / mask.sum()))
        mean_rel = (img[mask].mean(0) / ref[mask].mean(0) - 1.0) * 100.0
        share = sq.reshape(h // b, b, w // b, b).sum((1, 3)) / max(sq.sum(), 1e-30) * 100.0
        diff = ((img - ref).mean(2) * mask).reshape(h // b, b, w // b, b).mean((1, 3))
        base = (ref.mean(2) * mask).reshape(h // b, b, w // b, b).mean((1, 3))
        bias = diff / np.maximum(base, 1e-9) * 100.0
        print(f"{path}: RMSE {rmse:.5f}, image mean {' '.join(f'{m:+.2f}' for m in mean_rel)} % (r g b)")
        print(f"share of the squared error per {b}x{b} block (%):")
        print(np.array2string(np.round(share).astype(int), max_line_width=200))
        print(f"signed relative bias per {b}x{b} block (%):")
        print(np.array2string(np.round(bias).astype(int), max_line_width=200))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
