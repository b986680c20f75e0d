#!/usr/bin/env python3
"""Writes a procedural cloud as a Mitsuba 3 .vol grid (float32, 1 channel, x fastest).

A few overlapping soft blobs carved by three octaves of value noise, densities in [0, 1]
(the medium's `scale` sets the optical depth). Deterministic (fixed seed, pure Python: no
numpy needed). Default: 32 x 24 x 32 voxels, 98 kB, committed as
scenes/reference/volumes/cloud.vol for scenes/reference/hetero_cloud.xml.

    python3 bench/make_vol_cloud.py [--res 32 24 32] [--out scenes/reference/volumes/cloud.vol]
"""
import argparse
import math
import os
import random
import struct


def value_noise(seed, period):
    rng = random.Random(seed)
    lattice = [rng.random() for _ in range(period ** 3)]

    def at(i, j, k):
        return lattice[((k % period) * period + (j % period)) * period + (i % period)]

    def smooth(t):
        return t * t * (3 - 2 * t)

    def f(x, y, z):
        x, y, z = x * period, y * period, z * period
        i, j, k = math.floor(x), math.floor(y), math.floor(z)
        u, v, w = smooth(x - i), smooth(y - j), smooth(z - k)
        c = 0.0
        for di in (0, 1):
            for dj in (0, 1):
                for dk in (0, 1):
                    wt = (u if di else 1 - u) * (v if dj else 1 - v) * (w if dk else 1 - w)
                    c += wt * at(i + di, j + dj, k + dk)
        return c

    return f


def cloud(res, seed=16):
    rng = random.Random(seed)
    blobs = [((0.5, 0.45, 0.5), 0.30)]
    for _ in range(6):
        blobs.append(((rng.uniform(0.3, 0.7), rng.uniform(0.35, 0.6), rng.uniform(0.3, 0.7)), rng.uniform(0.12, 0.2)))
    octaves = [(value_noise(seed + o, 4 << o), 0.5 ** o) for o in range(3)]
    data = []
    for z in range(res[2]):
        for y in range(res[1]):
            for x in range(res[0]):
                p = ((x + 0.5) / res[0], (y + 0.5) / res[1], (z + 0.5) / res[2])
                b = 0.0
                for (c, r) in blobs:
                    d2 = sum((p[k] - c[k]) ** 2 for k in range(3)) / (r * r)
                    b = max(b, math.exp(-1.2 * d2))
                n = sum(a * f(*p) for f, a in octaves) / sum(a for _, a in octaves)
                v = max(0.0, min(1.0, 2.5 * b - 0.9 * n - 0.05))
                data.append(v)
    return data


def write_vol(path, res, data, bbox=(0.0, 0.0, 0.0, 1.0, 1.0, 1.0)):
    with open(path, "wb") as f:
        f.write(b"VOL")
        f.write(struct.pack("<B", 3))
        f.write(struct.pack("<iiiii", 1, res[0], res[1], res[2], 1))
        f.write(struct.pack("<6f", *bbox))
        f.write(struct.pack("<%df" % len(data), *data))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", type=int, nargs=3, default=[32, 24, 32])
    ap.add_argument("--seed", type=int, default=16)
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--out", default=os.path.join(here, "..", "scenes", "reference", "volumes", "cloud.vol"))
    a = ap.parse_args()
    data = cloud(a.res, a.seed)
    write_vol(a.out, a.res, data)
    filled = sum(1 for v in data if v > 0) / len(data)
    print("%s: %d x %d x %d, max %.3f, mean %.3f, %.0f %% of voxels non-zero" % (
        a.out, *a.res, max(data), sum(data) / len(data), 100 * filled))


if __name__ == "__main__":
    main()
