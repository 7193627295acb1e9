#!/usr/bin/env bash
# Runs the Google Benchmark programs of a Release build (bash scripts/setup.sh bench).
# The numbers quoted in docs/sim.md and docs/optim.md come from these runs; run on an
# otherwise idle machine and repeat (--benchmark_repetitions) for stable figures.
set -euo pipefail
cd "$(dirname "$0")/.."
B=build/release/bench
"$B/sim/sim_bench" --benchmark_counters_tabular=true "$@"
# The full icosahedron search (about a minute) is BM_SearchCanonical/12; the default
# filter keeps this run short.
"$B/optim/optim_bench" --benchmark_filter='-/12$' --benchmark_counters_tabular=true "$@"
