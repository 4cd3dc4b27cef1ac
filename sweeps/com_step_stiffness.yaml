# Fig. 3's CoM step: how big a step, and how stiff a CoM task, before the claims about the right hand
# stop holding? 3 step sizes (2, 5, 8 cm: factors of the paper's 5 cm) × 3 CoM stiffnesses (0.5, 1, 2 ×
# TORO's K_c), the three variants: 27 runs of 2.5 s (the step at 0.5 s; the peaks come within 1 s).
name: com_step_stiffness
description: >-
  Fig. 3's CoM step, shortened to 2 s after settling (step at 0.5 s), over the step size and the CoM
  stiffness K_c (both as factors of the paper's values).
scenarios: [../scenarios/com_step.yaml]
set: {settle_time: 0.5, duration: 2.0, steady_state_window: 0.5, references.com.position.time: 0.5}
axes:
  - {path: references.com.position.offset, name: step_scale, scale: true, values: [0.4, 1.0, 1.6]}
  - {path: controller.gains.K_c, name: K_c_scale, scale: true, values: [0.5, 1.0, 2.0]}
