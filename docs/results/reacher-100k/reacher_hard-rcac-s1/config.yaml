task: reacher_hard  # DMC task (configs/tasks/<task>.yaml must exist)
mode: rcac  # rcac: SAC-AE + curious agent; sac_ae: the paper's baseline; state: SAC on state vectors
seed: 1  # seeds networks, replay sampling, noise and the environment
num_env_steps: 100000  # run length in env steps (agent steps × action repeat)
action_repeat: 4  # env steps per agent step (set per task)
init_steps: 1000  # random agent steps before learning; then that many updates
eval_every: 5000  # env steps between evaluations (and one at step 0)
eval_episodes: 10  # episodes of tanh(mu) of the task policy per evaluation
threads: 2  # OpenMP threads of the learner; 0 = OMP_NUM_THREADS or all cores
image_size: 84  # square frame size in pixels
frame_stack: 3  # frames per observation
render_quality: dmc  # dmc: shadows, 4x MSAA, reflections; fast: none of them
replay_capacity: 80000  # transitions over all lanes
batch_size: 128  # transitions per update
replay_ratio: 1.0  # updates per agent step in multi-process runs; 0 = off
replay_slack: 8  # agent steps actors may run ahead of the ratio
num_filters: 32  # channels of every conv layer
num_conv_layers: 4  # conv layers of the encoder (first has stride 2)
feature_dim: 50  # size of the encoder's and the actor heads' features
hidden_dim: 1024  # width of the actor and Q MLPs
actor_log_std_min: -10.0  # lower end of log sigma
actor_log_std_max: 2.0  # upper end of log sigma
discount: 0.98999999999999999  # gamma
init_temperature: 0.10000000000000001  # initial alpha (both agents)
alpha_lr: 0.0001  # Adam learning rate of log alpha
alpha_beta: 0.5  # Adam beta1 of log alpha
actor_lr: 0.001  # Adam learning rate of the actors
actor_beta: 0.90000000000000002  # Adam beta1 of the actors
actor_update_every: 2  # updates between actor and alpha steps
critic_lr: 0.001  # Adam learning rate of the critics (and the encoder through them)
critic_beta: 0.90000000000000002  # Adam beta1 of the critics
critic_tau: 0.01  # soft-update rate of the target Q heads
encoder_tau: 0.050000000000000003  # soft-update rate of the target encoder
critic_target_update_every: 2  # updates between soft target updates
encoder_lr: 0.001  # Adam learning rate of the encoder in the RAE step
decoder_lr: 0.001  # Adam learning rate of the decoder
decoder_weight_lambda: 9.9999999999999995e-08  # L2 weight decay of the decoder
decoder_latent_lambda: 9.9999999999999995e-07  # lambda_z of the RAE's latent penalty
rae_bits: 5  # bit depth of the RAE's reconstruction target
p_curious: 0.20000000000000001  # probability that an actor step follows the curious policy
cure_reward_scale: 1.0  # r_cure multiplier (paper: 1)
cure_reward_normalize: false  # divide r_cure by a running std (paper: off)
cure_critic_encoder_grad: true  # the curious critic's gradient also trains the encoder (paper: on; off detaches it)
train_log_every: 100  # updates per train.csv row
checkpoint_every: 250  # updates between checkpoints; 0 = only at stop
checkpoint_keep: 2  # checkpoints kept in the run directory
checkpoint_replay: true  # the replay saved beside the newest checkpoint
publish_every: 1  # updates between weight publications
sync_check_every: 100  # updates between the comparisons of the learner's state hash across MPI ranks (0: never)
actors: 2  # actor processes of rcac-launch (the control block has 64 process slots)
actor_restarts: 5  # times rcac-launch restarts a dead actor (per lane) before it stops the run
eval_video: false  # save episode 0 of every evaluation as PNG frames (and mp4 when ffmpeg is installed)
replay_checksums: false  # every replay slot carries a checksum the learner verifies (tests, debugging)
precision: bf16  # the learner's conv/deconv products: fp32, or bf16 operands with fp32 sums (needs AVX512-BF16)
conv_kernel: winograd  # the fp32 stride-1 3x3 conv kernel (auto: winograd); a run's config.yaml names the one that ran it
bf16_kernel: avx512-bf16/direct/convs  # the bf16 kernels, family/variant/layers (none for fp32; auto: this CPU's best family, direct, convs); a run's config.yaml names the one that ran it
