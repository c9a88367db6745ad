base: ch4_sim2_hungarian
id: ch4_sim3_recoordination
description: As ch4_sim2, but F2's right motor loses 35 % at 45 s; the team re-coordinates to 65 % speed (thesis §4.3.3, Figs. 4.17–4.19)
thesis_section: 4.3.3
notes: >-
  Everything as ch4_sim2_hungarian (starts, slots, leader path, FDD, avoidance) except the fault, γ = 0.35 on
  F2's right motor at 45 s (the thesis's): non-severe (γ̂ < γ̄ = 0.65), so the leader's reference is
  time-scaled to 1 − γ̂ of its speed (docs/decisions.md's reading of eq. 4.38; `ftcc.recoordination: state_scaling`
  selects the literal eq. 4.38) and the followers follow its slower broadcast.
faults:
  - {robot: f2, wheel: right, t_s: 45.0, kind: loss_of_effectiveness, gamma: 0.35}
