# Paper Sec. III, Fig. 3 (simulation): step in the desired CoM position, evaluated at the right hand.
# Open choice (the paper gives only "a vertical jump of 0.05 m"): the step is applied at t = 1 s,
# so the plot shows 1 s of quiet standing before it, and is +0.05 m along world z.
name: com_step
paper: "Fig. 3 (simulation)"
description: >-
  The desired CoM position jumps 0.05 m upwards at t = 1 s. Expected: Int-over-CoM gives a clearly smaller
  right-hand position and orientation error than HRO and CoM-over-Int; CoM-over-Int is a bit worse than HRO.
robot: toro
variants: [int_over_com, com_over_int, hro]
settle_time: 2.0
duration: 8.0
evaluate: [hand_r_pos_err, hand_r_rot_err]
steady_state_window: 1.0
references:
  com:
    position: {kind: step, time: 1.0, offset: [0.0, 0.0, 0.05]}
