id: ch4_sim2_hungarian_leader
base: ch4_sim2_hungarian
description: The V of ch4_sim2_hungarian with the fault on the leader's left motor; a new leader is elected and the Hungarian algorithm re-assigns the diamond (thesis §6.2, leader election in the optimal-assignment case)
thesis_section: "6.2"
notes: >-
  The thesis leaves as future work the case where the leader itself fails under the optimal (Hungarian)
  assignment (§6.2). Everything as in ch4_sim2_hungarian (starts, slots, FDD on every robot, the diamond
  S1 [−2, −2], S2 [−2, 2], S3 [−4, 0] in the new leader's frame) except the fault: γ = 0.85 on the
  leader's left motor at 45 s. The leader's role goes to the first follower in label order, F1 (Remark
  4.2's labels, as in the graph method of §4.3.1; controllers.fault.ftcc), which takes over the leader's
  reference; the other three solve the 3 × 3 assignment to the diamond in F1's frame, and the old leader
  parks 2 m off its heading.
faults:
  - {robot: leader, wheel: left, t_s: 45.0, kind: loss_of_effectiveness, gamma: 0.85}
