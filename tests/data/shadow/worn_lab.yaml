# The "real lab" of twin shadow's tests and campaign (tests/twin/real/shadow, tools/shadow_campaign.py): the
# lab's ∞ on a worn robot, the hidden hardware of tests/twin/real/test_identify.py (docs/sim_to_real.md)
base: ch3_exp1_infinity
id: worn_lab
description: the lab's ∞ on a worn QGV (weak battery with internal resistance, heavier, lossy gearbox, stiff axles)
hardware:
  battery_v: 11.5
  battery_internal_resistance_ohm: 0.08
  mass_kg: 12.6
  gear_efficiency: 0.86
  wheel_coulomb_friction_nm: 0.03
