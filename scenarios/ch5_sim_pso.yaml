base: ch4_sim2_hungarian
id: ch5_sim_pso
description: As ch4_sim2 with the severe fault; Hungarian assignment, then minimum-time CPTD + PSO paths into the diamond (thesis §5.3, Table 5.1, Figs. 5.4–5.10)
thesis_section: "5.3"
notes: >-
  ch4_sim2_hungarian's team, path, fault (γ = 0.85 on F2's right motor at 45 s), FDD and Hungarian
  assignment (F1→S1, F3→S3, F4→S2). Then chapter 5 instead of the formation controller: the leader's reference
  comes to rest over 2 s (the thesis leaves the leader's motion open; a stopped leader makes the slots fixed
  points, which is what eq. 5.48's terminal constraint assumes), F2 leaves 1 m at 0.2 m/s 45° off its
  heading away from the team and stops there within 5 s (stopped where it was, it sat 0.52 m from the
  diamond's slot S2, F4's target: F4's body touched it once the team moved on), and 4 s later the supervisor plans with CPTD + PSO (Table 5.1: 300 particles, c1 = c2 = 2, k_max = 2000,
  v ∈ [0, 0.5] m/s, ω ∈ [−0.5, 0.5] rad/s, D = 0.5 m checked along the paths) from the followers'
  estimated poses to the slots around the stopped leader, with the leader and F2 as fixed obstacles;
  n = 2 intervals. The followers track the planned paths (the optimal (v, ω) as feedforward), then take
  their slots; the leader resumes. 100 s.
duration_s: 100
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
  after_decision_s: 40
