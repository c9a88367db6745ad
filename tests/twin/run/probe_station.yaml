id: probe_station
description: A plug-in leader that breaks the ground-station contract where it is told to (probe_station.py)
duration_s: 0.6
robots:
  - name: leader
    start: {x_m: 0.0, y_m: 0.0, heading_deg: 0}
    controller: {type: python, factory: "probe_station:make", params: {beside: [-0.75, 0.0, 0.0]}}
  - name: f1
    start: {x_m: -0.75, y_m: 0.0, heading_deg: 0}
    controller: {type: formation, leader: leader, distance_m: 0.75, angle_deg: 180, avoidance: true, fdd: true}
  - name: ext
    start: {x_m: 0.0, y_m: 1.5, heading_deg: 0}
    controller: {type: openloop, steps: [{t_s: 0.0, duty: [0.0, 0.0]}]}
