id: fdd_v_fault_free
base: ../scenarios/ch4_sim2_hungarian.yaml
description: Campaign scenario - the five-robot V of ch4_sim2_hungarian with no fault, at full length (90 s), for false-alarm rates under hardware spread
notes: >-
  Not an experiment of the thesis: the base of the FDD false-alarm campaign of the simulated five-robot
  team (docs/sweep.md). Every robot runs the drive-model FDD; any fault_detected is a false alarm.
faults: []
acceptance:
  false_alarms: {max: 0}
  collisions: {max: 0}
