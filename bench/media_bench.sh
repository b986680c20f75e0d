#!/usr/bin/env bash
# volpath samples/s: caustic vs Mitsuba 3 volpath (scalar_rgb and llvm_ad_rgb), same XML, same
# spp, same run, 2 threads (issue 16). Results in bench/RESULTS.md ("Participating media").
#   bash bench/media_bench.sh [SPP] [RES]
set -euo pipefail
cd "$(dirname "$0")/.."
spp=${1:-64}
res=${2:-128}
for s in media_fog_area media_glass_hg media_spot_rough media_emitter_inside media_camera_fog; do
    python3 bench/mitsuba_compare.py bench "scenes/reference/$s.xml" --spp "$spp" -D "res=$res" --threads 2 \
        --repeat 2 2>&1 | grep -v '^\[bench\]'
done
