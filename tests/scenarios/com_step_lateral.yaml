# Sensitivity of the com_step claim (issue: CI guard): another size and direction of the CoM step,
# 0.03 m to the left (world +y) instead of 0.05 m up. Shorter: the response has settled after 4 s.
name: com_step_lateral
paper: "Fig. 3 variation"
robot: toro
settle_time: 2.0
duration: 5.0
evaluate: [hand_r_pos_err, hand_r_rot_err]
references:
  com:
    position: {kind: step, time: 1.0, offset: [0.0, 0.03, 0.0]}
