# Sensitivity of the com_rotation claim: about the world y axis (pitch), 8 deg, 0.5 Hz, shorter ramps.
name: com_rotation_pitch
paper: "Fig. 4 variation"
robot: toro
settle_time: 2.0
duration: 9.0
evaluate: [hand_r_pos_err, hand_r_rot_err]
references:
  com:
    orientation: {kind: ramped_sine, axis: [0, 1, 0], amplitude_deg: 8, frequency: 0.5, ramp_up: 3, hold: 2, ramp_down: 3, start: 0.5}
plant:
  joint_damping: 2.0
