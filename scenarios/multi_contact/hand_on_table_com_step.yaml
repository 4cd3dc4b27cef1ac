# Multi-contact, Table I with a hand contact: Fig. 3's CoM step (+5 cm up at t = 1 s) with the right
# hand resting on a table (ψ = 3). The right hand is a balancing contact now (its force is part of F_bal,
# level 1); the interaction task holds the free left hand: Int over CoM ranks it above the CoM task,
# CoM over Int below, HRO does not decouple them. Evaluated at the free hand, as Fig. 3 at the right.
name: hand_on_table_com_step
paper: "Multi-contact: Fig. 3's CoM step, right hand on a table"
description: >-
  The right hand rests on a table (a point contact); the desired CoM jumps 0.05 m upwards at t = 1 s.
  Expected, as in Fig. 3: Int-over-CoM disturbs the free left hand far less than HRO and CoM-over-Int.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 6.0
evaluate: [hand_l_pos_err, hand_l_rot_err, com_pos_err]
steady_state_window: 1.0
references:
  com:
    position: {kind: step, time: 1.0, offset: [0.0, 0.0, 0.05]}
contacts:
  hand_r:
    point: [-0.04, 0.0, -0.08]  # under the hand's lowest corner, 8 cm below the hand frame (TORO)
    support: {size: [0.3, 0.3, 0.05], offset: [0.05, 0.0, 0.0]}
claims:
  - text: "Int-over-CoM: free-hand position error significantly smaller than HRO and CoM-over-Int"
    quantity: hand_l_pos_err
    statistic: peak
    subject: [int_over_com]
    others: [hro, com_over_int]
    bounds: [0, 0.5]
  - text: "Int-over-CoM: free-hand orientation error significantly smaller than HRO and CoM-over-Int"
    quantity: hand_l_rot_err
    statistic: peak
    subject: [int_over_com]
    others: [hro, com_over_int]
    bounds: [0, 0.5]
