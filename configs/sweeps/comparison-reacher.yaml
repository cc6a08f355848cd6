# comparison-reacher.yaml — the diagnostics where the seed paper says curiosity matters most: reacher_hard at 20 k env
# steps, both modes, seeds 1–2, bf16 conv layers, an evaluation (and diagnostics row) every 2 500 env steps,
# checkpoints every 250 updates. ≈ 5 000 updates per cell (the 1 000-update init burst, then one per agent step).
#   tools/rcac-sweep configs/sweeps/comparison-reacher.yaml --out runs/comparison-reacher --jobs 2
tasks: [reacher_hard]
modes: [rcac, sac_ae]
seeds: [1, 2]
num_env_steps: 20000
runner: train
set:
  precision: bf16
  eval_every: 2500
  checkpoint_every: 250
