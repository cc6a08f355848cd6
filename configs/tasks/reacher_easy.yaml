# reacher_easy: per-task settings (PlaNet protocol action repeat, dmc-tasks.md §4).
task: reacher_easy
action_repeat: 4
