# Not in the paper (issue 17): its formulation covers any disturbance, its experiments only static hand
# loads. A forward push on the pelvis during quiet standing; every variant must recover, on both robots.
# Open choices: 10 N·s over 0.1 s (100 N) on the floating base, at t = 0.5 s, 0.1 m/s of CoM velocity on
# TORO (0.11 on Talos): about two thirds of the smallest push a variant falls from (README "Pushes").
name: push_recovery
paper: "not in the paper: push recovery (issue 17)"
description: >-
  Quiet standing, hands held; a forward push of 10 N·s on the pelvis (100 N for 0.1 s) at t = 0.5 s.
  Expected from Table I: Int-over-CoM keeps the interaction (hand) task above the CoM task, so its
  hands stay still while the CoM is pushed; CoM-over-Int puts the CoM task first, so its CoM recovers
  best; HRO orders the tasks like Int-over-CoM without the projectors.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 1.0
duration: 6.0
evaluate: [hand_r_pos_err, com_pos_err, com_rot_err, cop_excursion, com_recovery_time]
steady_state_window: 1.0
pushes:
  - {frame: base, impulse: [10.0, 0.0, 0.0], start: 0.5, duration: 0.1}
# ratio = max(statistic of subject) / min(statistic of others), held if bounds[0] <= ratio <= bounds[1]
# (the paper scenarios' reading: "significantly smaller" = at most half, "better" < 1, "about equal"
# within 1.5 either way). com_recovery_time: seconds after the push until the CoM error stays within 5 mm.
claims:
  - text: "Int-over-CoM: the hands stay still (right-hand position error significantly smaller)"
    quantity: hand_r_pos_err
    statistic: peak
    subject: [int_over_com]
    others: [hro, com_over_int]
    bounds: [0, 0.5]
  - text: "CoM-over-Int: the smallest CoM position error"
    quantity: com_pos_err
    statistic: peak
    subject: [com_over_int]
    others: [hro, int_over_com]
    bounds: [0, 1.0]
  - text: "CoM-over-Int: the CoM recovers fastest"
    quantity: com_recovery_time
    statistic: peak
    subject: [com_over_int]
    others: [hro, int_over_com]
    bounds: [0, 1.0]
  - text: "HRO about equal to Int-over-CoM in the CoM position error (same task order)"
    quantity: com_pos_err
    statistic: rms
    subject: [hro]
    others: [int_over_com]
    bounds: [0.67, 1.5]
