# reacher_hard: per-task settings (PlaNet protocol action repeat, dmc-tasks.md §4).
task: reacher_hard
action_repeat: 4
