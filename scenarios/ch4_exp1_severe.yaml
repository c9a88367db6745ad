id: ch4_exp1_severe
description: Lab, three QGVs in a triangle on a circle; F2's left motor loses 92 % at 12 s, F2 parks and F1 moves abreast of the leader (thesis §4.4.1, Figs. 4.20–4.24)
thesis_section: 4.4.1
notes: >-
  The thesis's starts, slots (F1 0.75 m @225°, F2 0.75 m @135°), circle (eqs. 4.40–4.41) and fault
  (γ ≈ 0.92 on F2's left motor at 12 s); lab sensors and radio. Phase −π/2 as in ch3_exp2_triangle:
  eqs. 4.40–4.41 as printed start the reference at (0.9, −0.6), 1.7 m from the leader's start, while the
  printed start lies 0.33 m from the circle's point at phase −π/2; with it every follower starts within
  0.4 m of its slot. Headings 0° instead of the printed 100°: 0° is the circle's tangent at the
  leader's start (phase −π/2), and with it the printed follower starts lie on their slots (F1 exactly,
  F2 within 8 cm), while with 100° they are 0.4 m off and the leader must turn 100° on the spot at
  t = 0, sweeping its rear into F2 (one contact at 0.4 s on the physics plant). No shift is needed here (F1's start, y = −2.45, clears the south wall). After the
  decision the leader sends Fig. 4.6's two-robot line, 0.75 m abreast on the right (the thesis's 270°),
  and F2 leaves 0.4 m at 0.1 m/s 45° to its left (into the circle, away from the team) and stops; the
  leader's next pass there would come after 37 s, past the end. No obstacle avoidance, as in
  ch3_exp2_triangle (the robots are within d_max = 1.5 m of each other all the time). FDD on every robot.
  32 s (the thesis: "at t = 32 s the leader and the first follower end the planned mission").
duration_s: 32
sensors: lab
arena: lab
robots:
  - name: leader
    start: {x_m: -0.19, y_m: -1.92, heading_deg: 0}
    controller:
      type: trajectory_tracking
      fdd: true
      trajectory: {type: circle, center_m: [-0.1, -0.6], radius_m: 1.0, angular_rate_rad_s: 0.25, phase_rad: -1.5708}
  - name: f1
    start: {x_m: -0.69, y_m: -2.45, heading_deg: 0}
    controller: {type: formation, leader: leader, distance_m: 0.75, angle_deg: 225, fdd: true}
  - name: f2
    start: {x_m: -0.69, y_m: -1.474, heading_deg: 0}
    controller: {type: formation, leader: leader, distance_m: 0.75, angle_deg: 135, fdd: true}
faults:
  - {robot: f2, wheel: left, t_s: 12.0, kind: loss_of_effectiveness, gamma: 0.92}
ftcc:
  method: hungarian
  new_shape: line
  new_spacing_m: 0.75
  park_distance_m: 0.4
  park_speed_m_s: 0.1
  done_tolerance_m: 0.05
metrics:
  tracking_from_s: 5
  formation_from_s: 6
  after_decision_s: 8
