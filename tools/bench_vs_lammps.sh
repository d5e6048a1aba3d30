#!/usr/bin/env bash
# LAMMPS and rapier-dem on the same scenes in one run (see tools/bench_vs_lammps.py).
# Usage: tools/bench_vs_lammps.sh [SCENE.json ...]   (default: the checked-in bench scenes)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(benches/scenes/squares_32.json benches/scenes/squares_512.json benches/scenes/lattice_1024.json benches/scenes/pile_1000.json benches/scenes/hopper_2000.json)
for s in "${scenes[@]}"; do
  python3 tools/bench_vs_lammps.py "$s" --steps "${STEPS:-1000}"
  echo
done
