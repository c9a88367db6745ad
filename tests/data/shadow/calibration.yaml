# The worn robot's true hardware (worn_lab.yaml) as a twin identify file, with intervals like those twin
# identify gives on this robot's logs (docs/sim_to_real.md, seed 11); gear_efficiency is not fitted there
# (the twin carries R/η), so it has none
robots:
  leader:
    hardware: {battery_v: 11.5, battery_internal_resistance_ohm: 0.08, mass_kg: 12.6, gear_efficiency: 0.86, wheel_coulomb_friction_nm: 0.03}
    fitted:
      battery_v: {value: 11.5, ci95: 0.01}
      battery_internal_resistance_ohm: {value: 0.08, ci95: 0.002}
      mass_kg: {value: 12.6, ci95: 0.2, ci95_segments: 0.2}
      wheel_coulomb_friction_nm: {value: 0.03, ci95: 0.0012}
