#!/usr/bin/env bash
# Regenerates the Mitsuba 3 references checked by crates/caustic/tests/mitsuba_reference.rs:
# 32x32, box filter, 64 runs x 1024 spp (65536 samples per pixel: 16x fewer variance than the
# test's 4096-spp caustic render). Needs network access to PyPI once (bench/.venv).
set -euo pipefail
cd "$(dirname "$0")/.."
out=crates/caustic/tests/reference
for s in cornell_caustic cornell_glossy envmap_spheres constant_furnace textured; do
    python3 bench/mitsuba_compare.py reference "scenes/$s.xml" --out "$out" --spp 1024 --runs 64 -D res=32
done
