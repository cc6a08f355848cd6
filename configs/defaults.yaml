# defaults.yaml — every key of the run configuration with the paper's value (RCAC paper Table 1 and SAC-AE's
# defaults, docs/design.md §1). configs/tasks/<task>.yaml overrides per task, then --config FILE, then --set key=value.
# Every key must be present here; an unknown key anywhere is an error. `rcac-train --print-config` shows the result.

# run
task: cartpole_swingup
mode: rcac                    # rcac | sac_ae | state
seed: 1
num_env_steps: 500000         # env steps = agent steps x action_repeat
action_repeat: 1              # set per task (PlaNet protocol)
init_steps: 1000              # agent steps
eval_every: 10000             # env steps
eval_episodes: 10
threads: 0                    # 0 = OMP_NUM_THREADS, else every core

# observation
image_size: 84
frame_stack: 3
render_quality: dmc           # dmc | fast

# replay
replay_capacity: 80000
batch_size: 128
replay_ratio: 1.0             # updates per agent step (rcac-launch); 0 = unlimited
replay_slack: 8

# networks
num_filters: 32
num_conv_layers: 4
feature_dim: 50
hidden_dim: 1024
actor_log_std_min: -10.0
actor_log_std_max: 2.0

# SAC
discount: 0.99
init_temperature: 0.1
alpha_lr: 1.0e-4
alpha_beta: 0.5
actor_lr: 1.0e-3
actor_beta: 0.9
actor_update_every: 2
critic_lr: 1.0e-3
critic_beta: 0.9
critic_tau: 0.01
encoder_tau: 0.05
critic_target_update_every: 2

# RAE
encoder_lr: 1.0e-3
decoder_lr: 1.0e-3
decoder_weight_lambda: 1.0e-7
decoder_latent_lambda: 1.0e-6
rae_bits: 5

# curiosity
p_curious: 0.2
cure_reward_scale: 1.0
cure_reward_normalize: false
cure_critic_encoder_grad: true   # the curious critic's gradient also trains the encoder (false: detached)

# output
train_log_every: 100          # updates per train.csv row
checkpoint_every: 10000       # updates; 0 = only at stop
checkpoint_keep: 2
checkpoint_replay: true       # replay saved beside the newest checkpoint (ckpt-<update>.replay)
publish_every: 1
sync_check_every: 100         # mpirun rcac-launch: updates between the ranks' state-hash comparisons
actors: 2
actor_restarts: 5             # rcac-launch restarts a dead actor this many times per lane
eval_video: false             # episode 0 of each evaluation as PNG frames (+ mp4 with ffmpeg)
replay_checksums: false       # checksum every replay slot, verified when sampled
precision: fp32               # fp32 | bf16: the learner's conv/deconv products (bf16 needs AVX512-BF16)
conv_kernel: auto             # fp32 stride-1 3x3 kernel: auto | winograd | direct (auto: winograd; config.yaml names it)
bf16_kernel: auto             # none (fp32) | auto | family/variant/layers, e.g. avx512-bf16/direct/convs, auto's without AMX (docs/nn.md; config.yaml names it)
