# reacher-100k.yaml — the seed paper's strongest claim, tried: reacher_hard at 100 k env steps, both modes, seeds 1–3,
# bf16 conv layers (avx512-bf16/direct/convs: the layers whose learning check backs them, on this CPU kind's family;
# the committed partial cells ran it), an evaluation (and diagnostics row) every 5 000 env steps, checkpoints every 250 updates.
# 25 000 updates per cell (the 1 000-update init burst, then one per agent step at action repeat 4). Cells run seed by
# seed (both modes of seed 1 first), one at a time on both cores, so that a lost machine costs one cell's progress.
# The run folder lives outside the checkout, at $HOME/rcac-runs/reacher-100k, beside a copy of the binaries and of
# the tree that run it ($HOME/rcac-runs/bin/<commit>/); run it over as many sittings as it takes, each resuming
# from the newest checkpoint:
#   RCAC_HOME=$HOME/rcac-runs/bin/<commit>/home RCAC_BIN_DIR=$HOME/rcac-runs/bin/<commit> nice -n 19 \
#     tools/rcac-sweep configs/sweeps/reacher-100k.yaml --out $HOME/rcac-runs/reacher-100k --jobs 1
tasks: [reacher_hard]
modes: [rcac, sac_ae]
seeds: [1, 2, 3]
num_env_steps: 100000
runner: train
set:
  precision: bf16
  bf16_kernel: avx512-bf16/direct/convs
  eval_every: 5000
  checkpoint_every: 250
