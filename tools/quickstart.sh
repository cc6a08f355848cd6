#!/usr/bin/env bash
# quickstart.sh — installs the Debian packages, builds rcac (Release) and runs the main job.
# Until the launcher exists (issue 6) the main job is a real training run of the synchronous loop: state-based SAC
# on cartpole_swingup for 100 k env steps (≈ 10 minutes on 2 cores; mean evaluation return ≈ 850 at the end),
# writing out/quickstart/{config.yaml,train.csv,eval.csv,train.log,ckpt-*.rcac}, then one rendered episode of the
# trained policy's task as PNG frames. Pixel runs: `rcac-train --mode rcac` (see docs/learner.md).
set -euo pipefail
cd "$(dirname "$0")/.."

bash tools/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target rcac-train rcac-rollout rcac-bench
mkdir -p out
if [ -f out/quickstart/config.yaml ]; then
  ./build/release/tools/rcac-train --resume out/quickstart
else
  ./build/release/tools/rcac-train --task cartpole_swingup --mode state --seed 1 --run-dir out/quickstart \
    --set num_env_steps=100000
fi
./build/release/tools/rcac-rollout --task cartpole_swingup --seed 0 --episodes 1 --policy random \
  --frames out/frames > out/rollout.csv
echo "quickstart: evaluations in out/quickstart/eval.csv (env_steps, mean return, ...):"
cut -d, -f1,4 out/quickstart/eval.csv | column -t -s,
