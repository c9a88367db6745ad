id: fdd_graph_fault_free
base: ../scenarios/ch4_sim1_graph.yaml
description: Campaign scenario - the four-robot team of ch4_sim1_graph with no fault, at full length, for false-alarm rates under hardware spread
notes: >-
  Not an experiment of the thesis: the base of the FDD false-alarm campaign of the simulated four-robot
  team (docs/sweep.md). Every robot runs the drive-model FDD; any fault_detected is a false alarm.
faults: []
acceptance:
  false_alarms: {max: 0}
  collisions: {max: 0}
