id: ch3_sim4_moving_obstacles
description: Three QGVs in a triangle formation facing two moving obstacles (thesis §3.6.4, Figs. 3.16–3.18)
thesis_section: 3.6.4
notes: 'Team (both sim3 and sim4): the thesis''s starts and slot distances. Angle convention: with the project''s (docs/decisions.md) φ_d (counter-clockwise
  from the leader''s heading) the printed slots, F1 6.5 m @140° and F2 6.5 m @220°, put F1''s slot behind-left,
  (−5.1, −3.2) at t = 0, and F2''s behind-right, (2.1, −7.4): each follower starts on the opposite side of the leader
  from its slot (F1 5.8 m, F2 11.8 m away), and the two would cross the formation. The printed starts fit the slots
  only with the angle measured clockwise: in the frame of the leader (heading 60°) F1 starts 4.8 m behind and 1.6
  m to the right, F2 0.4 m behind and 6.7 m to the left. The scenario keeps the project''s (docs/decisions.md) convention and mirrors the angles
  instead: F1 @220° (behind-right), F2 @140° (behind-left), the same triangle as the thesis''s figures. Leader path
  (not given by the thesis): a straight line from its start (1, −1) at heading 5° and 0.43 m/s (the leader starts
  at 60° and turns onto it in ~5 s); chosen so that the moving obstacles of sim4 (whose paths are printed) meet
  the followers close to the printed times. Followers v_max = 0.6 m/s, ω_max = 1.5 rad/s (0.6 + h·1.5 = 0.9 m/s,
  within the wheels'' 0.98 m/s) so they can reach their slots and catch up after an avoidance while the leader drives
  at 0.43 m/s. Every robot runs the impedance avoidance (Remark 3.5); the robots stay ≥ 5 m apart, beyond d_max.
  Obstacles: obs1 at (32 − 0.2t, 6 − 0.2t), obs2 at (18 − 0.2t, 10 − 0.2t) (eqs. 3.48–3.49), 1 × 1 m, the only obstacles
  (the thesis''s case 4 names two). Measured (physics plant): F2''s correction starts at t = 33.3 s and F1''s at
  55.1 s (thesis 30 s and 50 s: with the leader at 0.43 m/s the followers reach the obstacles'' tracks 3–5 s later
  than in the thesis; a faster leader, 0.45 m/s, met them head-on and collided, a steeper path missed them). Closest
  approach 0.50 m (F2 and obs2); F1 passes obs1 at 1.09 m (a milder avoidance than in the thesis''s Fig. 3.17).
  The sensitivity is real: an obstacle crossing the robot''s path from the front-left at 0.28 m/s drifts toward
  the side the robot turns to, and at 0.40 m/s on heading 0° F1 came within 0.40 m of obs1. No collision; formation
  error RMS from t = 65 s.'
duration_s: 80
sensors: ideal
arena: field
robots:
- name: leader
  start:
    x_m: 1.0
    y_m: -1.0
    heading_deg: 60
  controller:
    type: trajectory_tracking
    avoidance: true
    trajectory:
      type: polyline
      corners_m:
      - - 1.0
        - -1.0
      - - 40.848
        - 2.486
      speed_m_s: 0.43
      closed: false
- name: f1
  start:
    x_m: 0.0
    y_m: -6.0
    heading_deg: 60
  controller:
    type: formation
    leader: leader
    distance_m: 6.5
    angle_deg: 220
    avoidance: true
    v_max_m_s: 0.6
    w_max_rad_s: 1.5
- name: f2
  start:
    x_m: -5.0
    y_m: 2.0
    heading_deg: 60
  controller:
    type: formation
    leader: leader
    distance_m: 6.5
    angle_deg: 140
    avoidance: true
    v_max_m_s: 0.6
    w_max_rad_s: 1.5
obstacles:
- name: obs1
  center_m:
  - 32.0
  - 6.0
  velocity_m_s:
  - -0.2
  - -0.2
- name: obs2
  center_m:
  - 18.0
  - 10.0
  velocity_m_s:
  - -0.2
  - -0.2
metrics:
  tracking_from_s: 10
  formation_from_s: 65
