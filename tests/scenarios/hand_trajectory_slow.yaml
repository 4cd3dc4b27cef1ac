# Sensitivity of the hand_trajectory claim: 0.15 m at 0.4 Hz, shorter ramps.
name: hand_trajectory_slow
paper: "Fig. 6 variation"
robot: toro
settle_time: 2.0
duration: 9.0
evaluate: [com_pos_err, com_rot_err]
references:
  hand_r:
    position: {kind: ramped_sine, direction: [0, 0, 1], amplitude: 0.15, frequency: 0.4, ramp_up: 3, hold: 2, ramp_down: 3, start: 0.5}
  hand_l:
    position: {kind: ramped_sine, direction: [0, 0, 1], amplitude: 0.15, frequency: 0.4, ramp_up: 3, hold: 2, ramp_down: 3, start: 0.5, phase_deg: 180}
plant:
  joint_damping: 2.0
