id: ch3_sim2_triangle
description: Three QGVs in a triangle formation, leader on a circle, obstacle-free (thesis §3.6.2, Figs. 3.10–3.12)
thesis_section: "3.6.2"
notes: >-
  The thesis's starts and slots as given, on the kinematic plant, as the thesis's simulations ran them:
  they fit point robots (the formation holds to < 0.1 mm) but not QGV-sized bodies. The robots start
  0.30 m and 0.25 m apart side by side while a QGV is 0.43 m wide over its tyres, so on the physics plant
  their bodies overlap at t = 0 (the twin refuses the start: ``--plant mujoco`` exits 2 naming the two
  robots), and a 0.5 m slot at 135°/225° would put a follower's front wheel inside the leader's rear
  corner. ``ch3_sim2_triangle_qgv`` is this scenario with the lab experiment's 0.75 m slots and starts
  0.55 m apart, on the physics plant, where the same controllers hold 0.3–1.0 cm / 0.1–0.34° RMS without
  contact.
duration_s: 23
plant: kinematic
sensors: ideal
arena: lab
robots:
  - name: leader
    start: {x_m: 1.1, y_m: -0.1, heading_deg: 100}
    controller:
      type: trajectory_tracking
      # eqs. 3.46–3.47 (3.47 misprints x for y): x = cos 0.25t, y = sin 0.25t
      trajectory: {type: circle, center_m: [0.0, 0.0], radius_m: 1.0, angular_rate_rad_s: 0.25}
  - name: f1
    start: {x_m: 0.8, y_m: -0.1, heading_deg: 100}
    controller: {type: formation, leader: leader, distance_m: 0.5, angle_deg: 135}
  - name: f2
    start: {x_m: 1.35, y_m: -0.1, heading_deg: 100}
    controller: {type: formation, leader: leader, distance_m: 0.5, angle_deg: 225}
metrics:
  tracking_from_s: 5
  formation_from_s: 8
