id: fdd_lab_faults
base: ../scenarios/ch4_exp1_severe.yaml
description: Campaign scenario - the lab's three-robot FDD team of ch4_exp1_severe with one loss-of-effectiveness fault to vary (robot, wheel, gamma, time)
notes: >-
  Not an experiment of the thesis: the base of the FDD detection campaign (docs/sweep.md). One fault,
  whose robot, wheel, γ and time twin sweep varies (faults.0.*); the decision threshold is γ̄ = 0.65
  (re-assign above, re-coordinate below).
faults:
  - {robot: f2, wheel: left, t_s: 12.0, kind: loss_of_effectiveness, gamma: 0.5}
acceptance:
  false_alarms: {max: 0}
  collisions: {max: 0}
