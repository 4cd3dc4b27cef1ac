# Sensitivity of the hand_step claim: both hands step 0.06 m down (and 0.04 m forward) instead of 0.1 m up.
name: hand_step_down
paper: "Fig. 5 variation"
robot: toro
settle_time: 2.0
duration: 5.0
evaluate: [com_pos_err, com_rot_err]
references:
  hand_r:
    position: {kind: step, time: 1.0, offset: [0.04, 0.0, -0.06]}
  hand_l:
    position: {kind: step, time: 1.0, offset: [0.04, 0.0, -0.06]}
