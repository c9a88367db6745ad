id: ch5_exp_pso
description: Lab, three QGVs and a virtual faulty fourth; Hungarian assignment to S1 [0.65, −0.65], S2 [−0.65, −0.65], then minimum-time CPTD + PSO paths (thesis §5.4, Figs. 5.11–5.16)
thesis_section: "5.4"
notes: >-
  The thesis's lab experiment "started from the reconfiguration stage with three robots": a four-robot
  team whose first follower (virtual, ``ftcc.virtual_fault``) has a severe fault; the leader sends the
  new slots S1 [0.65, −0.65] and S2 [−0.65, −0.65]; by the Hungarian algorithm F2 keeps its place and F3
  moves to S1. The thesis gives no poses; chosen (as ``controllers.reconfiguration.plan.ch5_exp_problem``):
  before the fault F1 at [0.65, −0.65] (= S1), F2 at [−0.65, −0.65] (= S2), F3 at [−0.65, 0.65] in the
  leader's frame, everyone heading east; the leader starts at (−1.0, 0.5) on a straight path east at
  0.15 m/s. F1's fault is reported at 1 s and it is taken to have stopped at (0.6, −1.1), 1.35 m ahead
  and 1.6 m right of where the leader comes to rest (a fixed obstacle for the planner, as F2 in §5.3). As
  in ch5_sim_pso the leader's reference comes to rest over 2 s, the team settles 1 s, CPTD + PSO (Table
  5.1, n = 2) plans from the estimated poses with the leader and the virtual F1 as fixed obstacles; F3's
  straight route to S1 passes through the leader, so D = 0.5 m is active. The followers track the plan,
  take their slots, and the leader resumes east. Lab sensors and radio; no FDD (the fault is virtual),
  no obstacle avoidance (as ch4_exp1). 25 s.
duration_s: 25
sensors: lab
arena: lab
robots:
  - name: leader
    start: {x_m: -1.0, y_m: 0.5, heading_deg: 0}
    controller:
      type: trajectory_tracking
      trajectory: {type: polyline, corners_m: [[-1.0, 0.5], [2.0, 0.5]], speed_m_s: 0.15, closed: false}
  - name: f2
    start: {x_m: -1.65, y_m: -0.15, heading_deg: 0}
    controller: {type: formation, leader: leader, distance_m: 0.9192, angle_deg: 225}
  - name: f3
    start: {x_m: -1.65, y_m: 1.15, heading_deg: 0}
    controller: {type: formation, leader: leader, distance_m: 0.9192, angle_deg: 135}
ftcc:
  method: hungarian
  new_slots_m: [[0.65, -0.65], [-0.65, -0.65]]
  virtual_fault: {robot: f1, slot_m: [0.65, -0.65], t_s: 1.0, wheel: right, gamma: 0.9, parked_at_m: [0.6, -1.1]}
  reconfiguration: pso
  pso_intervals: 2
  pso_settle_s: 1.0
metrics:
  tracking_from_s: 0.5
  formation_from_s: 0.5
  after_decision_s: 12
