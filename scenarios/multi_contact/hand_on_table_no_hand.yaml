# Multi-contact, the contrast to hand_on_table.yaml: the same CoM reference (12 cm forward over 4 s,
# ending 3 cm beyond TORO's toes at x = +0.13 m) with the soles alone (ψ = 2, no `contacts:`). Expected:
# the QP cannot place the CoP beyond the toes, relaxes the tasks (qp_status / relaxed columns) and the
# robot falls. `hwbc run` exits 1 for it: the fall is the result.
name: hand_on_table_no_hand
paper: "Multi-contact contrast: CoM 12 cm forward, no hand contact"
description: >-
  hand_on_table's CoM reference without the hand contact: the desired CoM moves 0.12 m forward over 4 s
  from t = 1 s, beyond the soles. Expected: relaxed QP ticks and a fall in every variant.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 9.0
evaluate: [com_pos_err, com_rot_err, hand_l_pos_err, hand_l_rot_err]
steady_state_window: 2.0
references:
  com:
    position: {kind: step, time: 1.0, offset: [0.12, 0.0, 0.0], ramp: 4.0}
