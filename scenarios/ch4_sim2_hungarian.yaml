id: ch4_sim2_hungarian
description: Five QGVs in a V; F2's right motor loses 85 % at 45 s, F2 parks and the Hungarian algorithm re-assigns a diamond (thesis §4.3.2, Figs. 4.11–4.16)
thesis_section: 4.3.2
notes: >-
  The thesis's starts, slots, fault and new formation. Slots (the project's convention, φ_d counter-clockwise from
  the leader's heading): F1 2√2 m @225° and F3 4√2 m @225° behind-right, F2 2√2 m @135° and F4 4√2 m @135°
  behind-left, i.e. (−2, ∓2) and (−4, ∓4) in the leader's frame, the frame of §4.3.2's cost matrix.
  Leader path (not given by the thesis): a straight line east from its start (1, −1) at 0.43 m/s (the
  speed of ch3_sim3). The printed starts fit the slots for a leader heading east: relative to the leader
  F1 starts at (−3, −2), F2 (−3, 3), F3 (−5, −4), F4 (−5, 5), each 1–1.4 m from its slot; the printed
  initial heading (60°) is kept, so the leader turns onto its path in the first seconds. Fault: eq. 4.9
  γ = 0.85 on F2's right motor at 45 s (the thesis's). FDD on every robot (the thesis's covariances); the
  FTCC supervisor decides from the median γ̂ over 0.5 s after detection. F2 then drives 2 m at 0.1 m/s
  45° off its heading away from the team (left) and stops; the leader sends S1 [−2, −2], S2 [−2, 2],
  S3 [−4, 0] (§4.3.2) and the healthy followers' costs are their distances to the slots in the leader's
  frame at decision time. Every robot runs the impedance avoidance (Remark 4.1: the parked F2 is an
  obstacle to the team). Followers v_max = 0.6 m/s, ω_max = 1.5 rad/s as in ch3_sim3. 90 s (the thesis
  gives no duration).
duration_s: 90
sensors: ideal
arena: field
robots:
  - name: leader
    start: {x_m: 1.0, y_m: -1.0, heading_deg: 60}
    controller:
      type: trajectory_tracking
      avoidance: true
      fdd: true
      trajectory: {type: polyline, corners_m: [[1.0, -1.0], [45.0, -1.0]], speed_m_s: 0.43, closed: false}
  - name: f1
    start: {x_m: -2.0, y_m: -3.0, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 2.8284271, angle_deg: 225, avoidance: true, fdd: true,
                 v_max_m_s: 0.6, w_max_rad_s: 1.5}
  - name: f2
    start: {x_m: -2.0, y_m: 2.0, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 2.8284271, angle_deg: 135, avoidance: true, fdd: true,
                 v_max_m_s: 0.6, w_max_rad_s: 1.5}
  - name: f3
    start: {x_m: -4.0, y_m: -5.0, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 5.6568542, angle_deg: 225, avoidance: true, fdd: true,
                 v_max_m_s: 0.6, w_max_rad_s: 1.5}
  - name: f4
    start: {x_m: -4.0, y_m: 4.0, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 5.6568542, angle_deg: 135, avoidance: true, fdd: true,
                 v_max_m_s: 0.6, w_max_rad_s: 1.5}
faults:
  - {robot: f2, wheel: right, t_s: 45.0, kind: loss_of_effectiveness, gamma: 0.85}
ftcc:
  method: hungarian
  new_slots_m: [[-2.0, -2.0], [-2.0, 2.0], [-4.0, 0.0]]
  park_distance_m: 2.0
  park_speed_m_s: 0.1
metrics:
  tracking_from_s: 10
  formation_from_s: 25
  after_decision_s: 30
