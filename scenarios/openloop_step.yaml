id: openloop_step
description: Open-loop PWM steps and a chirp per wheel, for motor and friction validation and identification
duration_s: 30
sensors: ideal
arena: field
robots:
  - name: leader
    start: {x_m: 0.0, y_m: 0.0, heading_deg: 0}
    controller:
      type: openloop
      # Steps of equal duty on both wheels (straight driving at three speeds, then reverse),
      # followed by a chirp on each wheel alone about a small common-mode duty.
      steps:
        - {t_s: 0.0, duty: [0.0, 0.0]}
        - {t_s: 1.0, duty: [0.2, 0.2]}
        - {t_s: 4.0, duty: [0.5, 0.5]}
        - {t_s: 7.0, duty: [0.0, 0.0]}
        - {t_s: 9.0, duty: [-0.3, -0.3]}
        - {t_s: 12.0, duty: [0.15, 0.15]}
      chirps:
        - {wheel: left, t_start_s: 14.0, t_end_s: 22.0, f0_hz: 0.2, f1_hz: 4.0, amplitude: 0.15}
        - {wheel: right, t_start_s: 22.0, t_end_s: 30.0, f0_hz: 0.2, f1_hz: 4.0, amplitude: 0.15}
