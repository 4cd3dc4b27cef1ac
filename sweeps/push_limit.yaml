# The largest survivable push (issue 17's push_recovery): per variant and direction (forward, sideways),
# the largest impulse on the pelvis (over 0.1 s, at 0.5 s) after which the run still ends `ok`, bisected
# to 5 N·s between 5 and 120 N·s. Shortened: 2.5 s of run (a fall comes within a second of the push).
name: push_limit
description: >-
  The largest pelvis impulse (0.1 s long, at 0.5 s) each variant survives, forward (+x) and sideways
  (+y), bisected to 5 N·s; push_recovery shortened to 2.5 s.
scenarios: [../scenarios/push_recovery.yaml]
set: {settle_time: 0.5, duration: 2.5}
axes:
  - {path: 'pushes[0].impulse', name: direction, values: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]}
  - {path: 'pushes[0].impulse', name: impulse_Ns, scale: true, bisect: [5, 120], tolerance: 5}
