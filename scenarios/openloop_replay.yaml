id: openloop_replay
description: Replays per-wheel PWM from a CSV (or a run directory's control.parquet) through the twin
duration_s: 12
sensors: ideal
arena: lab
robots:
  - name: leader
    start: {x_m: -1.0, y_m: 0.0, heading_deg: 0}
    controller:
      type: replay
      # A CSV with columns t, duty_left, duty_right (s, -, -), held between samples. To replay a run,
      # point `source` at its directory (e.g. runs/ch3_exp1_infinity) and set `robot` if needed.
      source: data/replay_s_turn.csv
