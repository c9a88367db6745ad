id: ch3_exp3_cluttered
description: Lab experiment, a leader and a follower in formation, the follower avoids an obstacle (thesis §3.7.3, Figs. 3.29–3.32)
thesis_section: "3.7.3"
notes: >-
  The thesis's starts and slot (1 m @135°, behind-left; the follower starts 0.46 m from it) as given;
  leader path, obstacle and duration are not given. Leader path (chosen to fit the twin's 6 × 6 m lab):
  from its start along its 20° heading to (2, −1.09), left to (2, 2), left toward (−2, 2), at 0.23 m/s with
  0.5 m corner blends (Remark 3.2: v_r never vanishes); 40 s (Fig. 3.32's last snapshot is at 36 s). The
  follower, inside the left turns, runs the impedance avoidance; the leader does not (Fig. 3.30 shows the
  follower's corrections). The follower does not avoid its own leader (``twin.robots.TrackingAdapter``):
  at 1 m, inside d_max = 1.5 m, the leader would push it off its slot all the time (0.26 m RMS); the
  thesis's corrections appear only while the obstacle is passed. Obstacle: a 0.3 × 0.3 m box at
  (0.6, 0.15), 0.54 m (edge to line) left of the follower's north leg (x = 1.29), 1.0 m from its first and
  third legs. Measured (physics plant, lab sensors): closest approach 0.64 m at t = 15.7 s; |ω_c| > 0.2 rad/s
  for t ∈ [6.6, 19.8] s. The thesis's window t ∈ [16.65, 21.65] s is not reproduced: in a 6 × 6 m lab
  with d_max = 1.5 m the obstacle is within range of the follower for most of the run (|ω_c| > 0.1 rad/s
  from 5 s to 32 s), so the correction grows and fades over ~13 s instead of 5 s (peak |ω_c| = 0.62 rad/s,
  v_c down to −0.27 m/s). No collision; the
  formation error (RMS from t = 25 s, after the obstacle) is 2 cm / 2.7°.
duration_s: 40
sensors: lab
arena: lab
robots:
  - name: leader
    start: {x_m: 0.05, y_m: -1.8, heading_deg: 20}
    controller:
      type: trajectory_tracking
      trajectory:
        type: polyline
        corners_m: [[0.05, -1.8], [2.0, -1.09], [2.0, 2.0], [-2.0, 2.0]]
        speed_m_s: 0.23
        blend_radius_m: 0.5
        closed: false
  - name: follower
    start: {x_m: -0.8, y_m: -0.92, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 1.0, angle_deg: 135, avoidance: true}
obstacles:
  - {name: box, center_m: [0.6, 0.15], size_m: [0.3, 0.3]}
metrics:
  tracking_from_s: 5
  formation_from_s: 25
