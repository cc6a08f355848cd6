# finger_spin: per-task settings (PlaNet protocol action repeat, dmc-tasks.md §4).
task: finger_spin
action_repeat: 2
