id: ch3_exp1_infinity
description: Lab experiment, one QGV tracks the ∞ trajectory through OptiTrack and radio (thesis §3.7.1, Figs. 3.22–3.23)
thesis_section: "3.7.1"
duration_s: 30
sensors: lab
arena: lab
robots:
  - name: leader
    # Thesis: start at (-0.16, -0.2); heading not given: the reference's heading at t = 0 (63.43°).
    start: {x_m: -0.16, y_m: -0.2, heading_deg: 63.43}
    controller:
      type: trajectory_tracking
      # eqs. 3.50–3.51 with the misprints fixed: x = 0.7 sin(2πt/30), y = 0.7 sin(4πt/30)
      trajectory: {type: lissajous, center_m: [0.0, 0.0], amplitude_m: [0.7, 0.7], period_s: 30}
metrics:
  tracking_from_s: 5
# what a run must show to pass (twin run: acceptance.* in metrics.json; twin sweep: the pass rate). The bound
# is 4× this build's nominal RMSE on seed 0 (7.3 mm): room for hardware spread, not for a broken tracker.
acceptance:
  tracking_rmse_m: {max: 0.03}
  collisions: {max: 0}
