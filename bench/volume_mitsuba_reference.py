#!/usr/bin/env python3
"""Expected gridvolume lookups from Mitsuba 3 itself, for crates/caustic/tests/volume_mitsuba.rs.

Writes two small .vol grids (1 and 3 channels, odd resolutions, pseudo-random values) and, for
every filter_type x wrap_mode, Mitsuba's eval at points inside and outside the unit cube (wrap
modes act there), plus points with use_grid_bbox and a to_world. Output:
crates/caustic/tests/volume_mitsuba/{grid1.vol,grid3.vol,expected.txt}.

    bench/.venv/bin/python bench/volume_mitsuba_reference.py
"""
import os
import random
import struct
import sys

import mitsuba as mi

mi.set_variant("scalar_rgb")

OUT = os.path.join(os.path.dirname(__file__), "..", "crates", "caustic", "tests", "volume_mitsuba")


def write_vol(path, res, channels, bbox, values):
    with open(path, "wb") as f:
        f.write(b"VOL")
        f.write(struct.pack("<B", 3))
        f.write(struct.pack("<iiiii", 1, res[0], res[1], res[2], channels))
        f.write(struct.pack("<6f", *bbox))
        f.write(struct.pack("<%df" % len(values), *values))


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = random.Random(16)
    grids = {}
    for channels, res in [(1, (5, 3, 4)), (3, (3, 4, 2))]:
        n = res[0] * res[1] * res[2] * channels
        values = [round(rng.uniform(0.0, 4.0), 3) for _ in range(n)]
        bbox = (-1.0, 0.5, 2.0, 1.0, 2.0, 3.0)
        name = "grid%d.vol" % channels
        write_vol(os.path.join(OUT, name), res, channels, bbox, values)
        grids[channels] = name
    points = [(rng.uniform(-0.3, 1.3), rng.uniform(-0.3, 1.3), rng.uniform(-0.3, 1.3)) for _ in range(12)]
    bbox_points = [(rng.uniform(-1.2, 1.2), rng.uniform(0.3, 2.2), rng.uniform(1.8, 3.2)) for _ in range(6)]
    lines = ["# file filter wrap use_grid_bbox to_world(scale,translate) x y z -> r g b (Mitsuba 3 %s, scalar_rgb)" % mi.__version__]
    for channels, name in grids.items():
        for filt in ["trilinear", "nearest"]:
            for wrap in ["clamp", "repeat", "mirror"]:
                for use_bbox, to_world, pts in [
                    (False, None, points),
                    (True, None, bbox_points),
                    (False, ((2.0, 1.0, 0.5), (0.5, -1.0, 0.0)), points),
                ]:
                    d = {"type": "gridvolume", "filename": os.path.join(OUT, name), "filter_type": filt,
                         "wrap_mode": wrap, "use_grid_bbox": use_bbox}
                    tw = "none"
                    if to_world is not None:
                        s, t = to_world
                        d["to_world"] = mi.ScalarTransform4f().translate(t) @ mi.ScalarTransform4f().scale(s)
                        tw = "%g,%g,%g,%g,%g,%g" % (s + t)
                    vol = mi.load_dict(d)
                    for p in pts:
                        if to_world is not None:
                            s, t = to_world
                            p = tuple(p[k] * s[k] + t[k] for k in range(3))
                        it = mi.Interaction3f()
                        it.p = mi.Point3f(*p)
                        v = vol.eval(it)
                        lines.append("%s %s %s %d %s %.7g %.7g %.7g -> %.7g %.7g %.7g" % (
                            name, filt, wrap, use_bbox, tw, p[0], p[1], p[2], v[0], v[1], v[2]))
    with open(os.path.join(OUT, "expected.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote", len(lines) - 1, "lookups to", OUT, file=sys.stderr)


if __name__ == "__main__":
    main()
