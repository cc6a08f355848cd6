#!/usr/bin/env bash
# quickstart.sh — installs the Debian packages, builds rcac (Release) and runs the main job.
# Until the launcher exists the main job is an honest rollout: one random-policy episode of cartpole_swingup,
# its state trajectory as CSV and every rendered frame as PNG plus a contact sheet, under out/.
set -euo pipefail
cd "$(dirname "$0")/.."

bash tools/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target rcac-rollout rcac-bench
mkdir -p out
./build/release/tools/rcac-rollout --task cartpole_swingup --seed 0 --episodes 1 --policy random \
  --frames out/frames > out/rollout.csv
echo "quickstart: $(($(wc -l < out/rollout.csv) - 1)) CSV rows (the reset row and one per agent step) in out/rollout.csv, frames in out/frames/"
