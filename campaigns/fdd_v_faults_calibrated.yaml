id: fdd_v_faults_calibrated
base: fdd_v_faults.yaml
description: 'Campaign scenario - the five-robot V of ch4_sim2_hungarian with one loss-of-effectiveness fault to
  vary (robot, wheel, gamma, time), with the FDD''s self-calibration (fdd_baseline_samples: 40)'
notes: 'As fdd_v_faults.yaml, every robot''s FDD learning its own healthy drive over its first 40 observable samples
  (2 s of driving; chosen, not tuned) and judging faults relative to it. The same --vary and --seed give the same
  hardware draws: a paired comparison.'
robots:
- name: leader
  start:
    x_m: 1.0
    y_m: -1.0
    heading_deg: 60
  controller:
    type: trajectory_tracking
    avoidance: true
    fdd: true
    trajectory:
      type: polyline
      corners_m:
      - - 1.0
        - -1.0
      - - 45.0
        - -1.0
      speed_m_s: 0.43
      closed: false
    fdd_baseline_samples: 40
- name: f1
  start:
    x_m: -2.0
    y_m: -3.0
    heading_deg: 60
  controller:
    type: formation
    leader: leader
    distance_m: 2.8284271
    angle_deg: 225
    avoidance: true
    fdd: true
    v_max_m_s: 0.6
    w_max_rad_s: 1.5
    fdd_baseline_samples: 40
- name: f2
  start:
    x_m: -2.0
    y_m: 2.0
    heading_deg: 60
  controller:
    type: formation
    leader: leader
    distance_m: 2.8284271
    angle_deg: 135
    avoidance: true
    fdd: true
    v_max_m_s: 0.6
    w_max_rad_s: 1.5
    fdd_baseline_samples: 40
- name: f3
  start:
    x_m: -4.0
    y_m: -5.0
    heading_deg: 60
  controller:
    type: formation
    leader: leader
    distance_m: 5.6568542
    angle_deg: 225
    avoidance: true
    fdd: true
    v_max_m_s: 0.6
    w_max_rad_s: 1.5
    fdd_baseline_samples: 40
- name: f4
  start:
    x_m: -4.0
    y_m: 4.0
    heading_deg: 60
  controller:
    type: formation
    leader: leader
    distance_m: 5.6568542
    angle_deg: 135
    avoidance: true
    fdd: true
    v_max_m_s: 0.6
    w_max_rad_s: 1.5
    fdd_baseline_samples: 40
