# cartpole_swingup: per-task settings (PlaNet protocol action repeat, dmc-tasks.md §4).
task: cartpole_swingup
action_repeat: 8
