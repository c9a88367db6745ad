base: ch4_exp1_severe
id: ch4_exp2_degraded
description: As ch4_exp1, but F2's left motor loses 38 % at 13 s; the team re-coordinates to 62 % speed (thesis §4.4.2, Figs. 4.25–4.28)
thesis_section: 4.4.2
notes: >-
  Everything as ch4_exp1_severe (starts, slots, circle with phase −π/2, lab sensors, FDD) except the fault:
  γ ≈ 0.38 on F2's left motor at 13 s (the thesis's), non-severe, so the leader's reference is time-scaled
  to 1 − γ̂ ≈ 62 % of its speed (Fig. 4.28). 40 s.
duration_s: 40
faults:
  - {robot: f2, wheel: left, t_s: 13.0, kind: loss_of_effectiveness, gamma: 0.38}
