base: ch3_exp2_triangle
id: ch3_exp2_triangle_nonlinear
description: ch3_exp2_triangle with the chapter-5 nonlinear leader–follower law on the followers (thesis §5.1, eqs. 5.1–5.27) instead of FL + LMPC
thesis_section: "5.1"
notes: >-
  The lab triangle of §3.7.2 (its notes), the leader unchanged (FL + LMPC on the circle); each follower
  runs ``controllers.formation.nonlinear``: the input–output linearising law of eqs. 5.26–5.27 at a
  point d = 0.2 m ahead of its axle, gains k1 = k2 = 1 /s (the thesis gives none; a 1 s error time
  constant), v ∈ [0, 0.5] m/s (Table 5.1). Compare its formation errors with ch3_exp2_triangle's.
robots:
- name: leader
  start:
    x_m: -0.05
    y_m: -1.75
    heading_deg: 100
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m:
      - -0.1
      - -0.3
      radius_m: 1.0
      angular_rate_rad_s: 0.25
      phase_rad: -1.5708
- name: f1
  start:
    x_m: -0.55
    y_m: -2.5
    heading_deg: 100
  controller:
    type: formation
    leader: leader
    distance_m: 0.75
    angle_deg: 225
    law: nonlinear
    k1_per_s: 1.0
    k2_per_s: 1.0
    lookahead_m: 0.2
- name: f2
  start:
    x_m: -0.75
    y_m: -1.02
    heading_deg: 100
  controller:
    type: formation
    leader: leader
    distance_m: 0.75
    angle_deg: 135
    law: nonlinear
    k1_per_s: 1.0
    k2_per_s: 1.0
    lookahead_m: 0.2
