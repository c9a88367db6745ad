id: ch3_exp2_triangle
description: Lab experiment, three QGVs in a triangle formation, leader on a circle, obstacle-free (thesis §3.7.2, Figs. 3.26–3.28)
thesis_section: "3.7.2"
notes: >-
  The thesis's slots as given, F1 0.75 m @225° (behind-right, outside the counter-clockwise circle),
  F2 0.75 m @135° (behind-left, inside); with the project's angle convention (φ_d counter-clockwise from the
  leader's heading) both followers start within 0.4 m of their slots. Two departures from the printed
  numbers, both needed on the twin's 6 × 6 m lab floor (walls at ±3 m). (1) The whole experiment,
  starts and circle, is shifted 0.3 m north: F1's printed start y = −2.8 puts its rear (0.25 m behind q)
  inside the south wall. Starts are the thesis's + (0, 0.3) m: L (−0.05, −1.75), F1 (−0.55, −2.5),
  F2 (−0.75, −1.02); circle centre (−0.1, −0.3) instead of (−0.1, −0.6). (2) Phase −π/2: eqs.
  3.52–3.53 as printed (phase 0) start the reference at (0.9, −0.6), 1.75 m from the leader's start;
  the leader's 1.75 m catch-up run drags the formation through F2 (77 collisions on the physics plant).
  The printed start lies 0.45 m from the circle's point at phase −π/2 (the one nearest to it), so the
  reference is x = cos(0.25t − π/2) − 0.1, y = sin(0.25t − π/2) − 0.3. The printed 100° heading does not
  match either phase (the tangent there is 0°); kept. Obstacle-free, as in the thesis: no avoidance
  (the robots stay within d_max = 1.5 m of each other, so the impedance avoidance would keep pushing
  the followers off their slots). Duration 40 s (the thesis gives none; Figs. 3.27–3.28 span about
  40 s), more than one circle (25.1 s).
duration_s: 40
sensors: lab
arena: lab
robots:
  - name: leader
    start: {x_m: -0.05, y_m: -1.75, heading_deg: 100}
    controller:
      type: trajectory_tracking
      trajectory: {type: circle, center_m: [-0.1, -0.3], radius_m: 1.0, angular_rate_rad_s: 0.25, phase_rad: -1.5708}
  - name: f1
    start: {x_m: -0.55, y_m: -2.5, heading_deg: 100}
    controller: {type: formation, leader: leader, distance_m: 0.75, angle_deg: 225}
  - name: f2
    start: {x_m: -0.75, y_m: -1.02, heading_deg: 100}
    controller: {type: formation, leader: leader, distance_m: 0.75, angle_deg: 135}
metrics:
  tracking_from_s: 5
  formation_from_s: 10
