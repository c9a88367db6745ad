id: ch3_sim3_static_obstacles
description: Three QGVs in a triangle formation among ten static 1 x 1 m obstacles (thesis §3.6.3, Figs. 3.13–3.15)
thesis_section: 3.6.3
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
  Obstacles (1 × 1 m, positions not given by the thesis, placed from the reference paths): obs1 and obs2 with their
  nearest corner exactly d_max = 1.5 m from the leader''s and F1''s reference lines (no force, as in the thesis);
  obs3 (0.75 m right of F1''s line, 0.25 m from it edge to line) and obs4 (0.9 m left) in F1''s way, obs5 (0.75
  m left) and obs6 (0.9 m right) in F2''s; obs7–obs10 more than 8 m from every path. Measured (physics plant): the
  corrections start at t = 28.15 s for F1 and 17.5 s for F2 (thesis 28 s and 18 s); the closest approach is 0.48
  m (q to the footprint; d_min = 0.5 m, 2 cm of lag of the impedance filter); no collision; the formation error
  is back below 1 mm within 10 s of the last obstacle (RMS from t = 60 s).'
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
  - 12.388
  - 2.046
- name: obs2
  center_m:
  - 22.284
  - -5.381
- name: obs3
  center_m:
  - 9.963
  - -5.163
- name: obs4
  center_m:
  - 14.745
  - -3.088
- name: obs5
  center_m:
  - 4.606
  - 4.262
- name: obs6
  center_m:
  - 9.462
  - 3.031
- name: obs7
  center_m:
  - 5.0
  - 12.0
- name: obs8
  center_m:
  - 20.0
  - 14.0
- name: obs9
  center_m:
  - 28.0
  - -14.0
- name: obs10
  center_m:
  - -2.0
  - -14.0
metrics:
  tracking_from_s: 10
  formation_from_s: 60
