#!/usr/bin/env bash
# Irradiance cache on the shipped scenes (bench/RESULTS.md): per-sample final gathering against
# the cache with and without gradients, 32², 16 spp, one thread, error against the committed
# Mitsuba 3 references. Prints a Markdown table; about 2 minutes.
#
#   bash bench/irradiance_cache_eval.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release -p caustic --test irradiance_cache irradiance_cache_on_shipped_scenes -- --ignored --nocapture \
    2>/dev/null | grep '^|'
