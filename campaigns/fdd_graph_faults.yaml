id: fdd_graph_faults
base: fdd_graph_fault_free.yaml
description: Campaign scenario - the four-robot team of ch4_sim1_graph with one loss-of-effectiveness fault to vary (robot, wheel, gamma, time)
notes: >-
  Not an experiment of the thesis: the base of the FDD detection campaign of the simulated four-robot
  team (docs/sweep.md). One fault, whose robot, wheel, γ and time twin sweep varies (faults.0.*); the
  decision threshold is γ̄ = 0.65 (re-assign above, re-coordinate below). The shipped fault (the
  leader's left motor at 80 s, γ = 0.9) is ch4_sim1_graph's.
faults:
  - {robot: leader, wheel: left, t_s: 80.0, kind: loss_of_effectiveness, gamma: 0.9}
