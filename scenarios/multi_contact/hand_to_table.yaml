# Multi-contact, contact transitions (issue 17, step 4): the right hand reaches a table under interaction
# control, becomes a balancing contact with its load ramped in, carries part of the weight while the CoM
# shifts forward, then lets go (load ramped out) and is an interaction task again, lifted off.
# The table's top sits 3 cm below the hand's contact point at the standing pose; the hand's reference
# goes 3.5 cm down, so its spring (K_hand 600 N/m) presses the last 5 mm on the table: ~3 N at touch.
# Timeline (s after t = 0): reach 0-1; engage 1.5, load 0 -> f_max over 0.5; CoM +6 cm over 2.5-4.5
# (within the soles: the soles alone can hold it after release); release 5.5, load -> 0 by 6.0, then
# the hand is lifted 3 cm over 6.0-6.5 from where it let go.
name: hand_to_table
paper: "Multi-contact: the right hand reaches a table, carries load, lets go"
description: >-
  The right hand moves 3.5 cm down onto a table under interaction control; at t = 1.5 s it becomes a
  balancing contact (a point contact), its normal-force bounds and F_bal^d share ramped from 0 over 0.5 s
  (capped at f_max = 60 N); the desired CoM moves 6 cm forward over 2 s; from t = 5.5 s the hand's load
  is ramped out over 0.5 s, it leaves the contact set and is lifted 3 cm under interaction control.
  Expected: bounded torque and wrench jumps at the switches, the hand at its cap (60 N) once the CoM has shifted,
  commanded and measured hand force in agreement, the hand on its captured reference after release.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 8.0
evaluate: [com_pos_err, hand_r_pos_err, hand_l_pos_err]
steady_state_window: 1.0
references:
  com:
    position: {kind: step, time: 2.5, offset: [0.06, 0.0, 0.0], ramp: 2.0}
  hand_r:
    position: {kind: step, time: 0.0, offset: [0.0, 0.0, -0.032], ramp: 1.0}
contacts:
  hand_r:
    point: [-0.04, 0.0, -0.08]  # under the hand's lowest corner, 8 cm below the hand frame (TORO)
    mu: 0.4
    f_min: 10.0
    f_des: 20.0
    f_max: 60.0
    support: {size: [0.3, 0.3, 0.05], offset: [0.05, 0.0, -0.03]}
    engage: 1.5
    release: 5.5
    ramp: 0.5
    lift: 0.03
