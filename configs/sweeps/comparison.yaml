# comparison.yaml — the committed RCAC-vs-SAC-AE comparison (docs/results.md): cartpole_swingup at 100 k env steps,
# both modes, seeds 1–2, bf16 conv layers (the learning check in docs/results.md; needs AVX512-BF16 — on a CPU without
# it resume with --set precision=fp32, no longer bit-identical), checkpoints every 250 updates so a stopped machine
# loses minutes. ≈ 12 500 updates per cell.
#   tools/rcac-sweep configs/sweeps/comparison.yaml --out runs/comparison --jobs 2
tasks: [cartpole_swingup]
modes: [rcac, sac_ae]
seeds: [1, 2]
num_env_steps: 100000
runner: train
set:
  precision: bf16
  checkpoint_every: 250
