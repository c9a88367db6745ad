id: ch3_sim1_infinity
description: One QGV tracks the ∞ trajectory (thesis §3.6.1, Figs. 3.7–3.9), ideal sensors
thesis_section: "3.6.1"
duration_s: 30
sensors: ideal
arena: lab
robots:
  - name: leader
    # Thesis: start at (1, 0.7); heading not given. Chosen: the reference's heading at t = 0,
    # atan2(4π·0.7/30, 2π·0.7/30) = 63.43°, so the initial error is the 0.22 m position offset only.
    start: {x_m: 1.0, y_m: 0.7, heading_deg: 63.43}
    controller:
      type: trajectory_tracking
      # eqs. 3.44–3.45 with the misprint fixed: x = 1.1 + 0.7 sin(2πt/30), y = 0.9 + 0.7 sin(4πt/30)
      trajectory: {type: lissajous, center_m: [1.1, 0.9], amplitude_m: [0.7, 0.7], period_s: 30}
metrics:
  tracking_from_s: 5
