id: pure_pursuit
description: A plug-in controller (examples/pure_pursuit.py) drives one QGV around the lab's square by pure pursuit
notes: >-
  Not a thesis experiment: the example of docs/plugins.md. The same 2 × 2 m square as ch3_exp1_square,
  without corner blends (pure pursuit cuts the corners by itself, by about its look-ahead), at 0.2 m/s,
  through the lab's OptiTrack and radio.
duration_s: 40
sensors: lab
arena: lab
robots:
  - name: leader
    start: {x_m: -1.0, y_m: 1.0, heading_deg: 0}
    controller:
      type: python
      factory: "pure_pursuit:make"
      params:
        corners_m: [[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]
        speed_m_s: 0.2
        lookahead_m: 0.3
