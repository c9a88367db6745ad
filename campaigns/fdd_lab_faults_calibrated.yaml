id: fdd_lab_faults_calibrated
base: fdd_lab_faults.yaml
description: 'Campaign scenario - the lab''s three-robot FDD team of ch4_exp1_severe with one loss-of-effectiveness
  fault to vary (robot, wheel, gamma, time), with the FDD''s self-calibration (fdd_baseline_samples: 40)'
notes: 'As fdd_lab_faults.yaml, every robot''s FDD learning its own healthy drive over its first 40 observable samples
  (2 s of driving; chosen, not tuned) and judging faults relative to it (controllers.fault.fdd.monitor.MonitorParams.baseline_samples).
  The same --vary and --seed give the same hardware draws: a paired comparison.'
robots:
- name: leader
  start:
    x_m: -0.19
    y_m: -1.92
    heading_deg: 0
  controller:
    type: trajectory_tracking
    fdd: true
    trajectory:
      type: circle
      center_m:
      - -0.1
      - -0.6
      radius_m: 1.0
      angular_rate_rad_s: 0.25
      phase_rad: -1.5708
    fdd_baseline_samples: 40
- name: f1
  start:
    x_m: -0.69
    y_m: -2.45
    heading_deg: 0
  controller:
    type: formation
    leader: leader
    distance_m: 0.75
    angle_deg: 225
    fdd: true
    fdd_baseline_samples: 40
- name: f2
  start:
    x_m: -0.69
    y_m: -1.474
    heading_deg: 0
  controller:
    type: formation
    leader: leader
    distance_m: 0.75
    angle_deg: 135
    fdd: true
    fdd_baseline_samples: 40
