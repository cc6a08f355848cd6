# finger_turn_hard: per-task settings (PlaNet protocol action repeat, dmc-tasks.md §4).
task: finger_turn_hard
action_repeat: 2
