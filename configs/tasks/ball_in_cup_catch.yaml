# ball_in_cup_catch: per-task settings (PlaNet protocol action repeat, dmc-tasks.md §4).
task: ball_in_cup_catch
action_repeat: 4
