base: ch4_sim2_hungarian
id: ch5_sim_pso
description: As ch4_sim2 with the severe fault; Hungarian assignment, then minimum-time CPTD + PSO paths into the diamond (thesis §5.3, Table 5.1, Figs. 5.4–5.10)
thesis_section: "5.3"
notes: >-
  ch4_sim2_hungarian's team, path, fault (γ = 0.85 on F2's right motor at 45 s), FDD and Hungarian
  assignment (F1→S1, F3→S3, F4→S2). Then chapter 5 instead of the formation controller: the leader's reference
  comes to rest over 2 s (the thesis leaves the leader's motion open; a stopped leader makes the slots fixed
  points, which is what eq. 5.48's terminal constraint assumes) while F2 drives out on its weak motor (at
  0.6 × 15 % of its v_max) to a parking place the transition check accepts, its body centre 2.1 m from every
  new slot's (beyond the followers' impedance avoidance, which would hold F4 off S2 for good); once it is
  parked and the team has settled 4 s, the supervisor plans with CPTD + PSO (Table 5.1: 300 particles,
  c1 = c2 = 2, k_max = 2000, v ∈ [0, 0.5] m/s, ω ∈ [−0.5, 0.5] rad/s, D checked along the paths, here
  between body centres: 0.68 m) from the followers' estimated poses to the slots around the stopped leader,
  with the leader and F2 as fixed obstacles; n = 2 intervals. The followers track the planned paths (the
  optimal (v, ω) as feedforward), then take their slots; the leader resumes. 140 s, the errors "after"
  from 75 s after the decision (F2's way out takes about 40 s).
duration_s: 140
ftcc:
  method: hungarian
  new_slots_m: [[-2.0, -2.0], [-2.0, 2.0], [-4.0, 0.0]]
  park_distance_m: 1.0
  park_speed_m_s: 0.2
  reconfiguration: pso
  pso_intervals: 2
metrics:
  tracking_from_s: 10
  formation_from_s: 25
  after_decision_s: 75
