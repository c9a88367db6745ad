id: fdd_v_faults
base: fdd_v_fault_free.yaml
description: Campaign scenario - the five-robot V of ch4_sim2_hungarian with one loss-of-effectiveness fault to vary (robot, wheel, gamma, time)
notes: >-
  Not an experiment of the thesis: the base of the FDD detection campaign of the simulated five-robot
  team (docs/sweep.md). One fault, whose robot, wheel, γ and time twin sweep varies (faults.0.*); the
  decision threshold is γ̄ = 0.65 (re-assign above, re-coordinate below). The shipped fault (f2's right
  motor at 45 s, γ = 0.85) is ch4_sim2_hungarian's.
faults:
  - {robot: f2, wheel: right, t_s: 45.0, kind: loss_of_effectiveness, gamma: 0.85}
