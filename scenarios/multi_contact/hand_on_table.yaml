# Multi-contact (issue 17, part 2): the right hand rests on a table from the start (ψ = 3: two soles and
# a point contact at the hand), then the desired CoM moves 12 cm forward over 4 s. TORO's CoM stands at
# x = 0.043 m, its soles reach x = +0.13 m: the CoM ends 3 cm beyond the toes, a pose the feet alone
# cannot hold (hand_on_table_no_hand.yaml is the same reference without the hand contact). Statics
# with the hand at x ≈ 0.43 m: the hand must carry at least m g · 0.033 / 0.30 ≈ 82 N.
# Table I with a hand contact: hand_r leaves the interaction task and joins the balancing task (its
# force is part of F_bal); the interaction task keeps hand_l. Evaluated: the CoM and the free hand.
name: hand_on_table
paper: "Multi-contact: right hand on a table, CoM 12 cm forward (beyond the soles)"
description: >-
  The right hand rests on a table (a point contact, force only, mu 0.4) from the start; the desired CoM
  moves 0.12 m forward over 4 s from t = 1 s and holds. Expected: every variant holds the CoM within a few mm
  in steady state, the hand carries the weight the soles' CoP limits cannot, and the commanded and measured
  hand force agree.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 9.0
evaluate: [com_pos_err, com_rot_err, hand_l_pos_err, hand_l_rot_err]
steady_state_window: 2.0
references:
  com:
    position: {kind: step, time: 1.0, offset: [0.12, 0.0, 0.0], ramp: 4.0}
contacts:
  hand_r:
    point: [-0.04, 0.0, -0.08]  # under the hand's lowest corner, 8 cm below the hand frame (TORO)
    mu: 0.4
    f_min: 10.0
    f_des: 20.0
    support: {size: [0.3, 0.3, 0.05], offset: [0.05, 0.0, 0.0]}
