id: fdd_lab_fault_free
base: ../scenarios/ch4_exp1_severe.yaml
description: Campaign scenario - the lab's three-robot FDD team of ch4_exp1_severe with no fault, at full length, for false-alarm rates under hardware spread
notes: >-
  Not an experiment of the thesis: the base of the FDD false-alarm campaign (docs/sweep.md). Every robot
  runs the project's drive-model FDD; any fault_detected is a false alarm. Vary the hardware with twin
  sweep (the realistic spread of docs/sweep.md) on seeds no tuning used.
faults: []
acceptance:
  false_alarms: {max: 0}
  collisions: {max: 0}
