#!/usr/bin/env bash
# quickstart.sh — installs the Debian packages, builds rcac (Release) and runs the main job: `rcac-launch --actors 2`
# on the default task (RCAC on cartpole_swingup from 84×84 pixels, the paper's settings) with a live status line,
# for RCAC_QUICKSTART_SECONDS (default 1200) and then a clean stop with a checkpoint. Running it again resumes the
# same run (out/quickstart) for another slice; the full 500 k env steps take many hours on 2 cores (docs/system.md).
# Watch it from another terminal with `./build/release/tools/rcac-inspect --list`.
set -euo pipefail
cd "$(dirname "$0")/.."

bash tools/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target rcac-launch rcac-inspect rcac-train rcac-rollout rcac-bench
seconds="${RCAC_QUICKSTART_SECONDS:-1200}"
mkdir -p out
if [ -f out/quickstart/config.yaml ]; then
  ./build/release/tools/rcac-launch --resume out/quickstart --seconds "$seconds"
else
  ./build/release/tools/rcac-launch --actors 2 --run-dir out/quickstart --seconds "$seconds"
fi
if [ -f out/quickstart/eval.csv ]; then
  echo "quickstart: evaluations in out/quickstart/eval.csv (env_steps, mean return):"
  cut -d, -f1,4 out/quickstart/eval.csv | column -t -s,
fi
