id: ch3_exp1_square
description: Lab experiment, one QGV tracks a square through OptiTrack and radio (thesis §3.7.1, Figs. 3.24–3.25)
thesis_section: "3.7.1"
notes: >-
  The thesis gives the start (−1.03, 1.1) and the duration (40 s), not the square. Chosen: corners
  (±1, ±1) m, travelled clockwise from the north side at 0.2 m/s (one lap of 7.57 m in 37.9 s),
  starting heading east, the reference's heading at t = 0 (the thesis gives none). Corner blend: each
  corner is rounded by a circular arc of radius 0.25 m tangent to both sides, so the reference speed is
  0.2 m/s everywhere and ω_r = −0.8 rad/s on a blend, 0 on a side. A sharp corner would need the robot
  to stop and turn in place: v_r = 0 there, the singularity of the dynamic compensator (ξ → 0,
  Remark 3.2); with the blend v_r never vanishes and ξ stays near 0.2 m/s (Theorem 3.2's condition
  3.15 holds along the whole path). The blend's jump in curvature (0 → 4 1/m) is a step in the
  reference acceleration (0.16 m/s²), well inside the LMPC's a_max = 1.5 m/s².
duration_s: 40
sensors: lab
arena: lab
robots:
  - name: leader
    start: {x_m: -1.03, y_m: 1.1, heading_deg: 0}
    controller:
      type: trajectory_tracking
      trajectory:
        type: polyline
        corners_m: [[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]
        speed_m_s: 0.2
        blend_radius_m: 0.25
        closed: true
metrics:
  tracking_from_s: 5
