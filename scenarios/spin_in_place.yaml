id: spin_in_place
description: Spin in place with opposite wheel duties (caster drag and yaw-rate validation against eq. 2.5)
duration_s: 12
sensors: ideal
arena: lab
robots:
  - name: leader
    start: {x_m: 0.0, y_m: 0.0, heading_deg: 0}
    controller:
      type: openloop
      steps:
        - {t_s: 0.0, duty: [0.0, 0.0]}
        - {t_s: 1.0, duty: [-0.15, 0.15]}
        - {t_s: 6.0, duty: [0.3, -0.3]}
        - {t_s: 11.0, duty: [0.0, 0.0]}
