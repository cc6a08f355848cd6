# finger_turn_easy: per-task settings (PlaNet protocol action repeat, dmc-tasks.md §4).
task: finger_turn_easy
action_repeat: 2
