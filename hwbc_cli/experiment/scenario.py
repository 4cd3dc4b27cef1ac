"""Scenario files: YAML -> frozen dataclasses, validated strictly at the edge.

Schema (keys marked * are required; every other key is optional; unknown keys are errors). Every number
has a physical range, given here and in `LIMITS` (why each bound: below)::

    name*: com_step                 # results/<name>/: a letter or _, then letters, digits, _ or -
    paper: "Fig. 3 (simulation)"    # free text, default ""
    description: ...                # free text, default ""
    robot*: toro                    # a folder <robots_dir>/<robot>/ holding robot.yaml (`hwbc run --robot` replaces it)
    variants: [int_over_com, com_over_int, hro]   # distinct names of params.VARIANTS, default all
    settle_time: 2.0                # 0 <= s <= 3600, default 2.0: standing before t = 0; references captured then
    duration*: 8.0                  # 0 < s <= 3600 after t = 0
    evaluate*: [hand_r_pos_err]     # distinct names of quantities.QUANTITIES; com_recovery_time needs pushes
    steady_state_window: 1.0        # 0 < s <= duration, default 1.0
    references:                     # keys: com or an interaction role of the robot (robot.yaml `frames`)
      <frame>: {position: TRAJ, orientation: TRAJ}  # each default {kind: constant}
    loads:                          # static masses (plant/disturbances.StaticLoad); the plant feels them, the controller not
      - {frame*: hand_r, mass*: 5.0, onset: 1.0}    # a role, contact, site or body of the robot;
                                                    # 0 < kg <= 200; 0 <= s < duration, default 0
      - {frame*: hand_l, mass*: {hand_payload: 1.0}}  # relative to the robot: k times its robot.yaml
                                                    # hand_payload [kg], 0 < k <= 10 (the product
                                                    # 0 < kg <= 200 too); the kg are what run.json records
    pushes:                         # constant world-frame forces for a while (plant/disturbances.Push); plant only
      - {frame*: base, impulse: [30, 0, 0], start*: 0.5, duration*: 0.1}
                                    # frame: base (the floating base body, at its CoM), or as for loads;
                                    # exactly one of force [N] (components -2e4 .. 2e4) or impulse [N·s]
                                    # (-1000 .. 1000; force = impulse / duration, within the force bound);
                                    # 0 <= start < duration; 0.001 <= duration <= 10 s, whole control
                                    # periods (1 ms), ending by the end of the run
    contacts:                       # support contacts (model/supports.py), balancing contacts after the soles
      hand_r:                       # an interaction role of the robot; it leaves the interaction task, so it
                                    # takes no moving `references` and no hand_r_* in `evaluate`; at least
                                    # one role stays interacting
        point: [0, 0, -0.04]        # the contact point: offset from the role frame's origin at the
                                    # standing pose, world axes, each -0.3 .. 0.3 m; default [0, 0, 0]
        mu: 0.4                     # 0 < mu <= 10, default 0.4 (Table II)
        f_min: 10.0                 # 0 .. 1962 N, default 10: a light touch that keeps the contact closed
        f_des: 20.0                 # f_min .. 1962 N, default 2 f_min: its normal force in F_bal^d (the
                                    # soles share the rest of the weight)
        Q_diag: [1e-3, 1e-3, 1e-3, 1, 1, 1e6]   # its QP weights, 1e-6 .. 1e6 (default: these; m_z heavy)
        support*:                   # a fixed box in the scene (MuJoCo only), touching only the hand's pad
          size*: [0.4, 0.5, 0.05]   # full edge lengths, world axes, 0.01 .. 2 m each
          offset: [0.1, 0, 0]       # centre of its top face minus the contact point at the standing
                                    # pose, each -2 .. 2 m; default [0, 0, 0] (the point on its top)
                                    # (controller.contact's f_min and mu, if given, apply to it too)
        f_max: 150.0                # cap on its normal force, f_des .. 1962 N; default none (required
                                    # with engage or release)
        engage: 1.5                 # schedule (experiment/transitions.py), s after t = 0; default: none,
        release: 6.0                # a balancing contact throughout. Before engage (settle included) and
        ramp: 0.5                   # from release + ramp on the role interacts (its references move it,
        lift: 0.03                  # its hand_r_* may be evaluated); its f_min, f_des and f_max are
                                    # scaled by 0 -> 1 over [engage, engage + ramp] and 1 -> 0 over
                                    # [release, release + ramp]; after that its reference is its pose
                                    # then, raised by lift [m] over ramp. engage + ramp < duration;
                                    # engage + ramp <= release; release + ramp < duration; ramp 1 ms ..
                                    # 60 s, default 0.5; lift 0 .. 0.3 m (with release), default 0
    controller:                     # overrides of params.ControllerParams (defaults: the robot's, else Table II)
      com_damping_z: damped         # params.COM_DAMPING_Z
      qp_backend: qpoases           # params.QP_BACKENDS
      friction: pyramid             # params.FRICTION_MODELS
      soft_order: [pose, int, com]  # a permutation of params.SOFT_TASKS
      soft_weight_base: 1.0e4       # 1e-6 .. 1e6 (the weights are base, base·1e2, base·1e4)
      posture_damping_reg: 0.1      # 0 .. 10; 0 (default) = the paper's exact projection of the posture damping
      arm_damping_floor: 1          # 0 .. 100, in units of D_pose; 0 = Table II's hand damping (DESIGN.md §6)
      gains: {K_c: [1500, 1500, 3000], K_pose: 10}  # fields of params.Gains, 3-lists or scalars as there;
                                                    # stiffness 0 < x <= 1e6, damping (D_*, B_*) 0 .. 1e6
      contact: {f_min: 50, mu: 0.4, Q_diag: [6 numbers]}  # on every contact (default: the robot's per
                                    # contact): f_min 0 .. 1962 N, 0 < mu <= 10; Q_diag 1e-6 .. 1e6
    claims:                         # what the paper says, checked by `hwbc compare` (results/claims.py)
      - text*: "CoM-over-Int best in CoM position error"   # the paper's words
        quantity*: com_pos_err      # one of `evaluate`
        statistic*: rms             # peak | rms | steady_state
        subject*: [com_over_int]    # ratio = max(stat of subject) / min(stat of others); variants listed above
        others*: [hro, int_over_com]
        bounds*: [0, 1.0]           # holds if low <= ratio <= high (0 <= low <= high <= 1000)
                                    # a per-run quantity (com_recovery_time) has only statistic: peak
    plant:                          # plant/params.PlantParams: MuJoCo-only, unknown to the controller; all off by default
      joint_damping: 0.0            # 0 .. 1000 N·m·s/rad on every actuated joint (viscous)
      joint_friction: 0.0           # 0 .. 1000 N·m (Coulomb: MuJoCo frictionloss)
      joint_armature: 0.0           # 0 .. 100 kg·m² added on every actuated joint
      model_error: {seed: 0, mass: 0.05, com: 0.005, inertia: 0.05, bodies: {torso: 1.1}}
                                    # relative std 0 .. 1, m 0 .. 1, relative std 0 .. 1 (per body, seeded);
                                    # bodies: name -> factor 0.1 .. 10
      torque: {lag: 0.002, delay: 1, noise: 0.1, seed: 0}   # 0 .. 0.1 s, 0 .. 100 control periods, 0 .. 1000 N·m std
      sensing: {q_noise: 1.0e-4, v_noise: 1.0e-3, q_quantum: 0, v_quantum: 0, base_noise: 1.0e-3, delay: 1, seed: 0}
                                    # std 0 .. pi rad, std 0 .. 100 rad/s, 0 (off) or 1e-9 .. pi rad,
                                    # 0 or 1e-9 .. 100 rad/s, std 0 .. pi rad per axis, 0 .. 100 control periods
                                    # seeds (model_error, torque, sensing): whole numbers 0 .. 2**32 - 1

TRAJ, an offset from the pose captured at t = 0 (trajectories.py turns it into a function of time)::

    {kind: constant}
    {kind: step, time*: 1.0, offset*: [0, 0, 0.05]}             # position [m], each -2 .. 2
    {kind: step, time*: 1.0, offset*: [0.12, 0, 0], ramp: 4}    # ramp 0 .. 3600 s (default 0, a jump):
                                                                # linear over [time, time + ramp]
    {kind: step, time*: 1.0, axis*: [1, 0, 0], angle_deg*: 10}  # orientation (world-frame axis), -180 .. 180
    {kind: ramped_sine, direction*: [0, 0, 1], amplitude*: 0.25, frequency*: 0.6,     # position, 0 < m <= 2
     ramp_up*: 5, hold*: 5, ramp_down*: 5, start: 0.5, phase_deg: 0}
    {kind: ramped_sine, axis*: [1, 0, 0], amplitude_deg*: 12, ...same timing keys...}  # 0 < deg <= 180

Times (time, start, onset) are >= 0 and before `duration`; 0 < frequency <= 50 Hz; ramp_up, hold,
ramp_down 0 .. 3600 s with a positive sum; phase_deg -360 .. 360; axis and direction have components
-1000 .. 1000 and a length >= 1e-6, and are normalised here. Numbers must be finite; integers are
accepted for floats, and a plain 1e-3 (a string to YAML 1.1) is read as a number.

Why the bounds (a number outside is a typo or a unit mix-up, not an experiment; inside them the run's
arithmetic stays finite, checked with the extreme values at the boundaries):

- times <= 3600 s: an hour of simulated time is 3.6 million control ticks (hours of wall time, GBs of
  time series); the paper's runs last < 20 s. 1e308 s used to overflow the tick count.
- lengths <= 2 m: a humanoid's reach (TORO is 1.74 m tall); an offset of 1e300 m overflowed numpy.
- angles <= 180 deg: every rotation about an axis is one of at most half a turn; phases a full turn.
- frequency <= 50 Hz: at least 20 control ticks (1 kHz) per period, far below Nyquist (500 Hz), and
  far above the tasks' bandwidth (K_c 1500 N/m on 76 kg: 0.7 Hz); a faster sine only makes it fall.
- load mass <= 200 kg: robot.yaml does not state the robot's mass (the engines compute it), so a fixed
  bound (model/spec.MAX_MASS, which bounds robot.yaml's hand_payload too): more than twice TORO's
  76.4 kg, more than any humanoid carries. f_min <= 200 kg · g = 1962 N for the same reason (a contact
  cannot be made to press more than such a weight). A load relative to the robot, {hand_payload: k}:
  0 < k <= 10, a factor (the paper's experiment is k = 1); ten times what a robot's spec says a hand
  carries is no experiment on it.
- pushes: impulse <= 1000 N·s per component, 200 kg at 5 m/s (more momentum than any push a humanoid
  survives standing: TORO's limits are tens of N·s, README "Pushes"); force <= 2e4 N per component,
  the largest impulse over 50 ms. Duration 1 ms .. 10 s: at least one control period, and a push,
  not a load (a force held longer is a static load: `loads`); whole control periods, because the
  plant applies forces per period and so delivers exactly force · duration. A push ends within the
  run, since the recovery is measured after its end.
- contacts: a contact point within 0.3 m of the hand frame (on the hand, not beside it); a support's
  edges 0.01 .. 2 m (thinner is no support for MuJoCo's soft contact, larger than a room is no table);
  f_des >= f_min, which the QP could never go below; mu, f_min and Q_diag as controller.contact.
  A schedule's ramp >= 1 ms (one control period; 0 would be a jump) and <= 60 s (longer is no
  transition); f_max >= f_des, required with a schedule (the ramp scales it: without a cap the QP loads
  the hand to its optimum in one tick); lift <= 0.3 m (a hand's reach off its support).
- mu <= 10: dry friction is below ~1.5 (rubber on concrete ~1); at 10 the friction limit never binds.
- gains <= 1e6 (a larger one is a typo); the QP weights Q_diag and soft_weight_base within 1e-6 .. 1e6:
  the QP is scaled by their square roots (Q_diag 5e-324 made TORO fall standing still).
- joint damping <= 1000 N·m·s/rad, friction and torque noise <= 1000 N·m: more than any humanoid joint's
  torque (TORO: at most 176 N·m); armature <= 100 kg·m²: more than the whole robot's inertia about its
  feet (~76 kg·m² for TORO).
- model error: relative std up to 100 %, CoM offsets up to 1 m (outside any link); body factors
  0.1 .. 10, the same 10 % floor as the random masses.
- torque lag <= 0.1 s: a torque loop slower than 1.6 Hz is no torque control; delays <= 100 control
  periods (0.1 s): no balance controller survives more.
- sensing: angle noise up to half a turn, velocity noise and quanta up to 100 rad/s (faster than any
  joint moves); a quantum is 0 (off) or >= 1e-9, finer than any encoder (5e-324 overflowed q / quantum).
- seeds: 32-bit whole numbers (numpy takes any; 32 bits are plenty and portable).
- claim bounds <= 1000: a ratio of two statistics of the same robot; wider says nothing a run can test.

Every problem is a ScenarioError ``file:line: field.path: what is wrong (what is allowed)``, e.g.
``s.yaml:5: duration: 1e+06 must be <= 3600 (0 < duration <= 3600 s; at most an hour: ...)``. The
reader collects: a bad value is noted and the rest of the file still checked, so one ScenarioError lists
every problem of a file, one per line, in file order (only a file that cannot be read or parsed, or is
not a mapping, stops at its first problem).
"""

from __future__ import annotations

import decimal
import math
import numbers
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, TypeVar

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode

from hwbc_cli.control.params import (
    COM_DAMPING_Z,
    FRICTION_MODELS,
    QP_BACKENDS,
    SOFT_TASKS,
    ControllerParams,
    for_robot,
)
from hwbc_cli.control.variants import VARIANTS
from hwbc_cli.errors import ModelError, ScenarioError, a_type
from hwbc_cli.experiment.quantities import NEEDS_PUSH, PER_RUN, QUANTITIES
from hwbc_cli.model.constants import CONTROL_DT, GRAVITY
from hwbc_cli.model.spec import DEFAULT_MU, MAX_MASS, ROLES, RobotSpec, load_spec, robots_dir
from hwbc_cli.model.supports import DEFAULT_RAMP, POINT_Q_DIAG, SupportBox, SupportContact
from hwbc_cli.plant.disturbances import BASE, Disturbance, Push, StaticLoad
from hwbc_cli.plant.params import ModelMismatch, PlantParams, Sensing, TorqueInterface
from hwbc_cli.yamlnodes import (
    NAME_RE,
    SET,
    Limits,
    NodeReader,
    apply_overrides,
    compose_file,
    field_name,
    join,
    override_path,
    parse_override,
    show,
)

MAX_BYTES = 1_000_000
# The bounds of the numbers (the module docstring says why each).
MAX_DURATION = 3600.0  # s: settle_time, duration and every time of a scenario
MAX_REACH = 2.0  # m: position offsets and amplitudes
MAX_FREQUENCY = 50.0  # Hz
# MAX_MASS (model/spec.py, 200 kg): a load; MAX_MASS · g bounds f_min
MAX_PAYLOAD_FACTOR = 10.0  # a load relative to the robot: k times its robot.yaml hand_payload
MAX_FORCE = MAX_MASS * GRAVITY  # N
MAX_PUSH_IMPULSE = 1000.0  # N·s per component: 200 kg at 5 m/s
MAX_PUSH_FORCE = 2.0e4  # N per component: MAX_PUSH_IMPULSE over 50 ms
MAX_PUSH_DURATION = 10.0  # s
MAX_GAIN = 1.0e6  # a gain or QP weight above this is a typo, not an experiment
MIN_WEIGHT = 1.0e-6  # the smallest QP weight (Q_diag, soft_weight_base)
MAX_JOINT_TORQUE = 1000.0  # N·m: joint friction, torque noise
MAX_DELAY = 100  # control periods (0.1 s at 1 kHz)
MAX_SEED = 2**32 - 1
MAX_RATIO = 1000.0  # claims: the bounds of a ratio of two statistics
MIN_QUANTUM = 1e-9  # rad, rad/s: a quantization step that is not 0 (off)
MIN_DIRECTION_NORM = 1e-6  # the length of an axis or direction before it is normalised
_HOUR = f"at most an hour: {MAX_DURATION / CONTROL_DT / 1e6:g} million control ticks"
_BEFORE_END = "and before the end (duration)"
_REACH = "a humanoid's reach"
_TORQUE = "more than any humanoid joint's torque (full-size humanoids: a few hundred N·m at most)"
_GAIN = "a larger gain is a typo, not an experiment"
_WEIGHT = "the QP is scaled by the square roots of its weights"
_TURN = "std; an angle beyond half a turn is no measurement"
_FAST = "faster than any joint moves"
# The range of every number a scenario reads, by key: a field path, or a name several fields share.
LIMITS: dict[str, Limits] = {
    "duration": Limits(0.0, MAX_DURATION, strict=True, unit="s", why=_HOUR),
    "settle_time": Limits(0.0, MAX_DURATION, unit="s", why=_HOUR),
    "steady_state_window": Limits(0.0, MAX_DURATION, strict=True, unit="s", why="and <= duration"),
    "time": Limits(0.0, MAX_DURATION, unit="s", why=_BEFORE_END),
    "start": Limits(0.0, MAX_DURATION, unit="s", why=_BEFORE_END),
    "ramp_up": Limits(0.0, MAX_DURATION, unit="s", why=_HOUR),
    "hold": Limits(0.0, MAX_DURATION, unit="s", why=_HOUR),
    "ramp_down": Limits(0.0, MAX_DURATION, unit="s", why=_HOUR),
    "offset": Limits(-MAX_REACH, MAX_REACH, unit="m", why=_REACH),
    "amplitude": Limits(0.0, MAX_REACH, strict=True, unit="m", why=_REACH),
    "angle_deg": Limits(
        -180.0, 180.0, unit="deg", why="any rotation about an axis is one of half a turn at most"
    ),
    "amplitude_deg": Limits(0.0, 180.0, strict=True, unit="deg", why="half a turn"),
    "phase_deg": Limits(-360.0, 360.0, unit="deg", why="a full turn either way"),
    "frequency": Limits(
        0.0,
        MAX_FREQUENCY,
        strict=True,
        unit="Hz",
        why="20 control ticks per period; far above the tasks' bandwidth",
    ),
    "axis": Limits(-1000.0, 1000.0, why="only the direction counts"),
    "direction": Limits(-1000.0, 1000.0, why="only the direction counts"),
    "loads.mass": Limits(
        0.0,
        MAX_MASS,
        strict=True,
        unit="kg",
        why="more than twice a full-size humanoid's mass, more than a humanoid holds",
    ),
    "loads.mass.hand_payload": Limits(
        0.0,
        MAX_PAYLOAD_FACTOR,
        strict=True,
        why="a factor of the robot's hand_payload (the paper's load is 1); ten times it is no experiment",
    ),
    "loads.onset": Limits(0.0, MAX_DURATION, unit="s", why=_BEFORE_END),
    "pushes.force": Limits(
        -MAX_PUSH_FORCE, MAX_PUSH_FORCE, unit="N", why="per component: the largest impulse over 50 ms"
    ),
    "pushes.impulse": Limits(
        -MAX_PUSH_IMPULSE,
        MAX_PUSH_IMPULSE,
        unit="N·s",
        why="per component: 200 kg at 5 m/s, more than any push a standing humanoid survives",
    ),
    "pushes.start": Limits(0.0, MAX_DURATION, unit="s", why=_BEFORE_END),
    "pushes.duration": Limits(
        CONTROL_DT,
        MAX_PUSH_DURATION,
        unit="s",
        why="at least one control period; a force held longer is a static load (loads)",
    ),
    "ramp": Limits(0.0, MAX_DURATION, unit="s", why=_HOUR),
    "contacts.point": Limits(-0.3, 0.3, unit="m", why="a point on the hand, not beside it"),
    "contacts.mu": Limits(0.0, 10.0, strict=True, why="dry friction is below ~1.5; at 10 it never binds"),
    "contacts.f_min": Limits(
        0.0, MAX_FORCE, unit="N", why=f"the weight of {MAX_MASS:g} kg; no contact of a humanoid presses more"
    ),
    "contacts.f_des": Limits(0.0, MAX_FORCE, unit="N", why=f"and >= f_min; the weight of {MAX_MASS:g} kg"),
    "contacts.Q_diag": Limits(MIN_WEIGHT, MAX_GAIN, why=_WEIGHT),
    "contacts.engage": Limits(0.0, MAX_DURATION, unit="s", why=_BEFORE_END),
    "contacts.release": Limits(0.0, MAX_DURATION, unit="s", why="after engage + ramp, before the end"),
    "contacts.ramp": Limits(
        CONTROL_DT,
        60.0,
        unit="s",
        why="at least one control period (0 would be a jump); a minute of ramping is no transition",
    ),  # fmt: skip
    "contacts.f_max": Limits(
        0.0, MAX_FORCE, strict=True, unit="N", why=f"and >= f_des; the weight of {MAX_MASS:g} kg"
    ),
    "contacts.lift": Limits(0.0, 0.3, unit="m", why="upwards, off the support, within the arm's reach"),
    "contacts.support.size": Limits(
        0.01, MAX_REACH, unit="m", why="thinner is no support for a soft contact; larger is no table"
    ),
    "contacts.support.offset": Limits(-MAX_REACH, MAX_REACH, unit="m", why=_REACH),
    "controller.soft_weight_base": Limits(
        MIN_WEIGHT, MAX_GAIN, why="the soft weights are base, base·1e2, base·1e4; " + _WEIGHT
    ),
    "controller.posture_damping_reg": Limits(0.0, 10.0, why="0 is the paper's exact projection"),
    "controller.arm_damping_floor": Limits(
        0.0, 100.0, why="in units of D_pose: 0 is Table II's hand damping, 100 x D_pose overdamps every arm"
    ),
    "stiffness": Limits(0.0, MAX_GAIN, strict=True, unit="N/m or N·m/rad", why=_GAIN),
    "damping": Limits(0.0, MAX_GAIN, unit="N·s/m or N·m·s/rad", why=_GAIN),
    "controller.contact.f_min": Limits(
        0.0, MAX_FORCE, unit="N", why=f"the weight of {MAX_MASS:g} kg; no contact of a humanoid presses more"
    ),
    "controller.contact.mu": Limits(
        0.0, 10.0, strict=True, why="dry friction is below ~1.5; at 10 the friction limit never binds"
    ),
    "controller.contact.Q_diag": Limits(MIN_WEIGHT, MAX_GAIN, why=_WEIGHT),
    "plant.joint_damping": Limits(0.0, 1000.0, unit="N·m·s/rad", why="at 1 rad/s " + _TORQUE),
    "plant.joint_friction": Limits(0.0, MAX_JOINT_TORQUE, unit="N·m", why=_TORQUE),
    "plant.joint_armature": Limits(
        0.0,
        100.0,
        unit="kg·m²",
        why="more than a whole humanoid's inertia about its feet (~100 kg·m² at most)",
    ),
    "plant.model_error.mass": Limits(0.0, 1.0, why="a relative std: 100 %"),
    "plant.model_error.com": Limits(0.0, 1.0, unit="m", why="std; a CoM a metre off is outside any link"),
    "plant.model_error.inertia": Limits(0.0, 1.0, why="a relative std: 100 %"),
    "plant.model_error.bodies": Limits(
        0.1, 10.0, why="a factor; the random masses stop at 10 % of nominal too"
    ),
    "plant.torque.lag": Limits(
        0.0, 0.1, unit="s", why="a torque loop of less than 1.6 Hz bandwidth is no torque control"
    ),
    "plant.torque.noise": Limits(0.0, MAX_JOINT_TORQUE, unit="N·m", why="std; " + _TORQUE),
    "plant.sensing.q_noise": Limits(0.0, math.pi, unit="rad", why=_TURN),
    "plant.sensing.v_noise": Limits(0.0, 100.0, unit="rad/s", why="std; " + _FAST),
    "plant.sensing.q_quantum": Limits(0.0, math.pi, unit="rad", why="0 is off; half a turn"),
    "plant.sensing.v_quantum": Limits(0.0, 100.0, unit="rad/s", why="0 is off; " + _FAST),
    "plant.sensing.base_noise": Limits(0.0, math.pi, unit="rad", why=_TURN + " (per axis)"),
    "delay": Limits(
        0,
        MAX_DELAY,
        unit="control periods",
        why=f"{MAX_DELAY * CONTROL_DT:g} s; no balance controller survives more",
    ),
    "seed": Limits(0, MAX_SEED, why="a 32-bit seed"),
    "bounds": Limits(0.0, MAX_RATIO, why="a ratio of two statistics; wider says nothing a run can test"),
}
DEFAULT_SETTLE_TIME = 2.0
DEFAULT_CONTACT_F_MIN = 10.0  # N: a light touch keeps a support contact closed (the soles': 50)
DEFAULT_STEADY_STATE_WINDOW = 1.0
TRAJECTORY_KINDS = ("constant", "step", "ramped_sine")
STATISTICS = ("peak", "rms", "steady_state")
_CLAIM_KEYS = ("text", "quantity", "statistic", "subject", "others", "bounds")
_TOP_KEYS = (
    "name",
    "paper",
    "description",
    "robot",
    "variants",
    "settle_time",
    "duration",
    "evaluate",
    "steady_state_window",
    "references",
    "loads",
    "pushes",
    "contacts",
    "controller",
    "plant",
    "claims",
)
_CONTACT_KEYS = ("point", "mu", "f_min", "f_des", "Q_diag", "support")
_SCHEDULE_KEYS = ("engage", "release", "ramp", "f_max", "lift")  # in SupportContact's order
_CHOICES = {"com_damping_z": COM_DAMPING_Z, "qp_backend": QP_BACKENDS, "friction": FRICTION_MODELS}
_SINE_TIMING = ("frequency", "ramp_up", "hold", "ramp_down")
# (kind, rotational) -> (required keys, optional keys) besides `kind`
_TRAJ_KEYS = {
    ("constant", False): ((), ()),
    ("constant", True): ((), ()),
    ("step", False): (("time", "offset"), ("ramp",)),
    ("step", True): (("time", "axis", "angle_deg"), ("ramp",)),
    ("ramped_sine", False): (("direction", "amplitude", *_SINE_TIMING), ("start", "phase_deg")),
    ("ramped_sine", True): (("axis", "amplitude_deg", *_SINE_TIMING), ("start", "phase_deg")),
}
T = TypeVar("T")
D = TypeVar("D")  # a placeholder's type

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class TrajectorySpec:
    """One reference offset, field names as in the YAML; fields not used by `kind` are None."""

    kind: str = "constant"
    time: float | None = None  # step: switch time [s]
    offset: Vec3 | None = None  # position step [m]
    axis: Vec3 | None = None  # orientation step / sine: unit rotation axis, world frame
    angle_deg: float | None = None  # orientation step
    direction: Vec3 | None = None  # position sine: unit direction
    amplitude: float | None = None  # position sine [m]
    amplitude_deg: float | None = None  # orientation sine
    frequency: float | None = None  # [Hz]
    ramp_up: float | None = None  # [s]
    hold: float | None = None  # [s]
    ramp_down: float | None = None  # [s]
    start: float | None = None  # sine: start of the ramp-up [s]
    phase_deg: float | None = None
    ramp: float | None = None  # step: spread linearly over [time, time + ramp] [s]; None: a jump

    def to_dict(self) -> dict[str, Any]:
        return {k: _plain(v) for k, v in asdict(self).items() if v is not None}


@dataclass(frozen=True)
class Reference:
    position: TrajectorySpec = TrajectorySpec()
    orientation: TrajectorySpec = TrajectorySpec()


Load = StaticLoad  # the scenario's `loads` entries


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims about a scenario, as a ratio between variants:
    ratio = max(statistic of `subject`) / min(statistic of `others`); it holds if low <= ratio <= high."""

    text: str  # the paper's words
    quantity: str
    statistic: str  # peak | rms | steady_state
    subject: tuple[str, ...]
    others: tuple[str, ...]
    low: float
    high: float

    def to_dict(self) -> dict[str, Any]:
        return {"text": self.text, "quantity": self.quantity, "statistic": self.statistic,
                "subject": list(self.subject), "others": list(self.others), "bounds": [self.low, self.high]}  # fmt: skip

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Claim:
        """The inverse of to_dict (a resolved scenario's claims, as run.json keeps them)."""
        low, high = d["bounds"]
        return cls(
            d["text"], d["quantity"], d["statistic"], tuple(d["subject"]), tuple(d["others"]), low, high
        )


@dataclass(frozen=True)
class Scenario:
    path: Path
    name: str
    paper: str
    description: str
    robot: str
    variants: tuple[str, ...]
    settle_time: float
    duration: float
    evaluate: tuple[str, ...]
    steady_state_window: float
    references: dict[str, Reference]  # every frame (com and each hand), missing ones constant
    loads: tuple[StaticLoad, ...]
    params: ControllerParams = field(default_factory=ControllerParams)
    plant: PlantParams = field(default_factory=PlantParams)
    robot_digest: str = ""  # RobotSpec.digest of the robot files it was resolved against
    claims: tuple[Claim, ...] = ()
    overrides: tuple[
        str, ...
    ] = ()  # the `--set PATH=VALUE` applied to the file, in order (run.json records them)
    pushes: tuple[Push, ...] = ()
    contacts: tuple[SupportContact, ...] = ()  # support contacts after the robot's soles (model/supports.py)

    @property
    def disturbances(self) -> tuple[Disturbance, ...]:
        """Everything the plant applies and the controller does not know (plant/disturbances.py)."""
        return (*self.loads, *self.pushes)

    @property
    def push_end(self) -> float | None:
        """When the last push ends [s] (the recovery time counts from here); None without pushes."""
        return max((p.end for p in self.pushes), default=None)

    def to_dict(self) -> dict[str, Any]:
        """The fully resolved scenario; yaml.safe_dump of it is a valid scenario file (path not included)."""
        return {
            "name": self.name,
            "paper": self.paper,
            "description": self.description,
            "robot": self.robot,
            "variants": list(self.variants),
            "settle_time": self.settle_time,
            "duration": self.duration,
            "evaluate": list(self.evaluate),
            "steady_state_window": self.steady_state_window,
            "references": {
                f: {"position": r.position.to_dict(), "orientation": r.orientation.to_dict()}
                for f, r in self.references.items()
            },
            "loads": [{"frame": ld.target, "mass": ld.mass, "onset": ld.onset} for ld in self.loads],
            "controller": _plain(asdict(self.params)),
            "plant": _plain(asdict(self.plant)),
            "claims": [c.to_dict() for c in self.claims],
            # only when there are pushes: the resolved scenarios (and hashes) from before pushes stay
            **({"pushes": [_push_dict(p) for p in self.pushes]} if self.pushes else {}),
            # likewise only when there are support contacts
            **({"contacts": {c.role: c.to_dict() for c in self.contacts}} if self.contacts else {}),
        }


def _push_dict(p: Push) -> dict[str, Any]:
    """A push as the file gave it: its impulse if it was given one, else its force."""
    given = {"impulse": list(p.impulse)} if p.impulse is not None else {"force": list(p.force)}
    return {"frame": p.target, **given, "start": p.start, "duration": p.duration}


Overrides = Sequence[str] | Mapping[str, Any]


def load_scenario(
    path: str | Path,
    robots: str | Path | None = None,
    robot: str | None = None,
    overrides: Overrides = (),
) -> Scenario:
    """Read and validate one scenario file; every problem is a ScenarioError naming file, line and
    field. robots: the robots folder (default model.spec.robots_dir()); robot: use this robot instead
    of the file's (`--robot`), resolved and checked as if the file named it; overrides: `--set`
    values, "PATH=VALUE" strings (VALUE in YAML) or a {PATH: value} mapping, applied to the file's
    tree before it is read, so they meet the same schema (their problems read `--set PATH: ...`)."""
    path, file = Path(path), str(path)
    root = compose_file(path, file, MAX_BYTES)
    sets = _override_pairs(overrides)
    if root is None and not sets:
        raise ScenarioError(f"{file}:1: (top level): the file is empty; expected keys {', '.join(_TOP_KEYS)}")
    return _read(apply_overrides(root, sets), file, path, robots, robot, sets)


def scenario_from_dict(
    data: Mapping[str, Any],
    robots: str | Path | None = None,
    robot: str | None = None,
    overrides: Overrides = (),
    source: str = "<dict>",
) -> Scenario:
    """A scenario from a Python mapping shaped like a scenario file (e.g. `yaml.safe_load` of one, or
    Scenario.to_dict()), validated by the same schema; problems read `<dict>: field.path: ...`."""
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{source}: (top level): expected a mapping, got {type(data).__name__}")
    try:
        root = yaml.compose(yaml.safe_dump(_plain(dict(data)), sort_keys=False), Loader=yaml.SafeLoader)
    except yaml.YAMLError as e:  # a value yaml cannot represent (an object, not numbers and strings)
        raise ScenarioError(f"{source}: (top level): not representable as YAML: {e}") from None
    sets = _override_pairs(overrides)
    return _read(apply_overrides(root, sets), source, Path(source), robots, robot, sets, lines=False)


def _read(
    root: Node,
    file: str,
    path: Path,
    robots: str | Path | None,
    robot: str | None,
    sets: list[tuple[str, str]],
    lines: bool = True,
) -> Scenario:
    reader = _Reader(file, Path(robots) if robots is not None else robots_dir(), robot)
    reader.with_lines = lines
    s = reader.scenario(root, path)
    return replace(s, overrides=tuple(f"{p}={v}" for p, v in sets)) if sets else s


def _override_pairs(overrides: Overrides) -> list[tuple[str, str]]:
    """(PATH, VALUE as YAML text) of each override: "PATH=VALUE" strings, (PATH, value) pairs or a
    {PATH: value} mapping, whose values are dumped as YAML flow (numpy numbers and arrays, Decimal and
    Fraction as plain numbers). Anything else is one ScenarioError naming what it got."""
    if isinstance(overrides, str):
        overrides = [overrides]
    if isinstance(overrides, Mapping):
        items: list[tuple[Any, Any]] = list(overrides.items())
    elif isinstance(overrides, Iterable) and not isinstance(overrides, bytes):
        items, texts = [], []
        for o in overrides:
            if isinstance(o, str):
                texts.append(parse_override(o))
            elif isinstance(o, tuple | list) and len(o) == 2:
                items.append((o[0], o[1]))
            else:
                raise ScenarioError(
                    f"{SET}: expected 'PATH=VALUE' strings or (PATH, value) pairs, got {a_type(o)}"
                )
        if texts and items:
            raise ScenarioError(f"{SET}: give 'PATH=VALUE' strings or (PATH, value) pairs, not both")
        if texts:
            return texts
    else:
        raise ScenarioError(
            f"{SET}: expected a {{PATH: value}} mapping or 'PATH=VALUE' strings, got {a_type(overrides)}"
        )
    pairs = []
    for path, v in items:
        if not isinstance(path, str):
            raise ScenarioError(
                f"{SET}: a field path is a string such as 'controller.gains.K_c', got {a_type(path)}"
            )
        override_path(path)
        try:
            text = yaml.safe_dump(_plain(v), default_flow_style=True, width=1 << 20).strip()
        except (yaml.YAMLError, TypeError, ValueError):
            raise ScenarioError(
                f"{SET} {path}: {a_type(v)} is not a number, string, list or mapping"
            ) from None
        pairs.append((path, text.removesuffix("\n...").strip()))
    return pairs


def load_scenarios(
    paths: Iterable[str | Path],
    robots: str | Path | None = None,
    robot: str | None = None,
    overrides: Overrides = (),
) -> list[Scenario]:
    """Files as given, a directory as every *.yaml and *.yml in it (sorted); names must be unique
    across the batch. Every problem of every file is reported: one ScenarioError, in file order."""
    problems: list[str] = []
    scenarios: list[Scenario] = []
    seen: dict[str, Path] = {}
    for p in map(Path, paths):
        files = [p]
        if p.is_dir():
            files = sorted([*p.glob("*.yaml"), *p.glob("*.yml")])
            if not files:
                problems.append(f"{p}: directory holds no *.yaml or *.yml scenario files")
        for f in files:
            try:
                s = load_scenario(f, robots, robot, overrides)
            except ScenarioError as e:
                problems += e.problems
                continue
            if s.name in seen:
                problems.append(f"{f}: name: {s.name!r} is also the name of {seen[s.name]} (results collide)")
                continue
            seen[s.name] = f
            scenarios.append(s)
    if problems:
        raise ScenarioError(*problems)
    return scenarios


def _plain(v: Any) -> Any:
    """Tuples -> lists, recursively, None entries of mappings dropped (defaults), numbers of numpy,
    Decimal and Fraction as Python's, numpy arrays as lists, so the result is YAML/JSON-safe and
    reads back as the same scenario (a notebook's np.linspace values work as overrides)."""
    if isinstance(v, Mapping):
        return {k: _plain(x) for k, x in v.items() if x is not None}
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    if v is None or type(v) in (bool, int, float, str):  # exactly: np.float64 is a float subclass
        return v
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real | decimal.Decimal):
        return float(v)
    if type(v).__module__ == "numpy" and hasattr(v, "tolist"):  # an ndarray or a numpy scalar
        return _plain(v.tolist())
    return v


class _Reader(NodeReader):
    """Walks the composed node tree of a scenario file; every node keeps its line for the error message.
    It collects: a bad value is noted and a placeholder stands in, so every section is still checked."""

    kind = "scenario"
    collect = True

    def __init__(self, file: str, robots_dir: Path, robot: str | None = None) -> None:
        super().__init__(file)
        self.robots_dir = robots_dir
        self.robot_override = robot

    def num(self, node: Node, path: str, key: str) -> float:
        """A number in LIMITS[key]; `key` names the range (plant.torque.lag), `path` the field."""
        return self.within(node, path, LIMITS[key])

    def opt(
        self, top: dict[str, Node], key: str, default: D, read: Callable[..., T], *args: Any, **kwargs: Any
    ) -> T | D:
        """read(top[key], *args, **kwargs) if the key is there (default if not, or if it is bad)."""
        return self.attempt(default, read, top[key], *args, **kwargs) if key in top else default

    # -- sections ------------------------------------------------------------------------------------------
    def scenario(self, root: Node, path: Path) -> Scenario:
        top = self.mapping(root, "", _TOP_KEYS, required=("name", "robot", "duration", "evaluate"))
        name = self.opt(top, "name", None, self.scenario_name)
        spec = self.opt(top, "robot", None, self.robot_spec)
        duration = self.opt(top, "duration", None, self.num, "duration", "duration")
        window = self.opt(
            top, "steady_state_window", DEFAULT_STEADY_STATE_WINDOW,
            self.num, "steady_state_window", "steady_state_window",
        )  # fmt: skip
        if duration is not None and window > duration:
            self.note(
                top.get("steady_state_window", top["duration"]),
                "steady_state_window",
                f"{window:g} s is longer than the duration {duration:g} s",
            )
        variants = self.opt(top, "variants", VARIANTS, self.names, "variants", VARIANTS)
        noted = len(self.problems)
        evaluate = self.opt(top, "evaluate", (), self.names, "evaluate", tuple(QUANTITIES))
        known = evaluate if len(self.problems) == noted else tuple(QUANTITIES)  # for the claims' check
        refs = {f: Reference() for f in ("com", *(spec.frames if spec is not None else ROLES))}
        refs.update(self.opt(top, "references", {}, self.references, tuple(refs), duration))
        paper = self.opt(top, "paper", "", self.string, "paper")
        description = self.opt(top, "description", "", self.string, "description")
        settle_time = self.opt(
            top, "settle_time", DEFAULT_SETTLE_TIME, self.num, "settle_time", "settle_time"
        )
        loads = self.opt(top, "loads", (), self.loads, spec, duration)
        pushes = self.opt(top, "pushes", (), self.pushes, spec, duration)
        contacts = self.opt(top, "contacts", (), self.contacts, spec, duration)
        if contacts:
            self.contact_roles(top, contacts, refs, evaluate)
        for q in NEEDS_PUSH:
            if q in evaluate and not pushes and "pushes" not in top:
                self.note(top["evaluate"], "evaluate", f"{q} is measured after a push: add pushes")
        params = self.attempt(ControllerParams(), self.controller, top.get("controller"), spec)
        plant = self.opt(top, "plant", PlantParams(), self.plant, spec)
        claims = self.opt(top, "claims", (), self.claims, known)
        self.raise_problems()
        assert name is not None and spec is not None and duration is not None  # else a problem was noted
        return Scenario(
            path=path,
            name=name,
            paper=paper,
            description=description,
            robot=spec.name,
            variants=variants,
            settle_time=settle_time,
            duration=duration,
            evaluate=evaluate,
            steady_state_window=window,
            references=refs,
            loads=loads,
            params=params,
            plant=plant,
            robot_digest=spec.digest,
            claims=claims,
            pushes=pushes,
            contacts=contacts,
        )

    def scenario_name(self, node: Node) -> str:
        name = self.string(node, "name")
        if not NAME_RE.match(name):
            self.fail(
                node,
                "name",
                f"{name[:40]!r} is not a simple identifier (a letter or _, then "
                "letters, digits, _ or -; at most 64 characters)",
            )
        return name

    def robot_spec(self, node: Node) -> RobotSpec:
        """The spec of the file's robot, or of the --robot override (checked as if the file named it),
        with its gains checked against control.params.Gains."""
        name = self.string(node, "robot") if self.robot_override is None else self.robot_override
        where = "robot" if self.robot_override is None else f"robot (--robot {self.robot_override})"
        try:
            spec = load_spec(name, self.robots_dir)
            for_robot(spec)
            return spec
        except ModelError as e:
            *first, last = e.problems or ("",)
            for problem in first:
                self.note(node, where, problem)
            self.fail(node, where, last)

    def references(self, node: Node, frames: tuple[str, ...], duration: float | None) -> dict[str, Reference]:
        out = {}
        for frame, v in self.mapping(node, "references", frames, what="frame").items():
            out[frame] = self.attempt(Reference(), self.reference, v, join("references", frame), duration)
        return out

    def reference(self, node: Node, path: str, duration: float | None) -> Reference:
        entry = self.mapping(node, path, ("position", "orientation"))
        return Reference(
            *(
                self.attempt(
                    TrajectorySpec(), self.trajectory, entry[k], join(path, k), k == "orientation", duration
                )
                if k in entry
                else TrajectorySpec()
                for k in ("position", "orientation")
            )
        )

    def trajectory(self, node: Node, path: str, rotational: bool, duration: float | None) -> TrajectorySpec:
        kinds = ", ".join(TRAJECTORY_KINDS)
        if not isinstance(node, MappingNode):
            self.fail(node, path, f"expected a mapping with kind: {kinds}; got {show(node)}")
        kind_node = next((v for k, v in node.value if isinstance(k, ScalarNode) and k.value == "kind"), None)
        if kind_node is None:
            self.fail(node, join(path, "kind"), f"required key missing (one of {kinds})")
        kind = self.string(kind_node, join(path, "kind"), TRAJECTORY_KINDS)
        required, optional = _TRAJ_KEYS[(kind, rotational)]
        entries = self.mapping(node, path, ("kind", *required, *optional), required)
        values: dict[str, Any] = {"start": 0.0, "phase_deg": 0.0} if kind == "ramped_sine" else {}
        noted = len(self.problems)
        for key, v in entries.items():
            if key != "kind":
                values[key] = self.attempt(None, self.trajectory_value, v, join(path, key), key, duration)
        if len(self.problems) > noted or any(values.get(k) is None for k in required):
            return TrajectorySpec()  # a placeholder: the problems are noted
        if kind == "ramped_sine" and values["ramp_up"] + values["hold"] + values["ramp_down"] <= 0.0:
            self.fail(node, path, "ramp_up + hold + ramp_down must be > 0")
        return TrajectorySpec(kind=kind, **values)

    def trajectory_value(self, node: Node, path: str, key: str, duration: float | None) -> Any:
        if key in ("axis", "direction"):
            return self.vector(node, path, 3, unit=True, limits=LIMITS[key], min_norm=MIN_DIRECTION_NORM)
        if key == "offset":
            return self.vector(node, path, 3, limits=LIMITS[key])
        value = self.num(node, path, key)
        if key in ("time", "start"):
            self.before_end(node, path, value, duration)
        return value

    def before_end(self, node: Node, path: str, t: float, duration: float | None) -> None:
        """A time of the scenario (a step, a sine's start, a load's onset) lies before its end."""
        if duration is not None and t >= duration:
            self.fail(node, path, f"{t:g} s is not before the end ({duration:g} s)")

    def loads(self, node: Node, spec: RobotSpec | None, duration: float | None) -> tuple[StaticLoad, ...]:
        out = []
        for i, item in enumerate(self.sequence(node, "loads", "{frame, mass, onset} mappings")):
            load = self.attempt(None, self.load, item, join("loads", i), spec, duration)
            if load is not None:
                out.append(load)
        return tuple(out)

    def load(
        self, node: Node, path: str, spec: RobotSpec | None, duration: float | None
    ) -> StaticLoad | None:
        entry = self.mapping(node, path, ("frame", "mass", "onset"), ("frame", "mass"))
        po = join(path, "onset")
        onset = self.opt(entry, "onset", 0.0, self.num, po, "loads.onset")
        if "onset" in entry:
            self.attempt(None, self.before_end, entry["onset"], po, onset, duration)
        target = self.opt(entry, "frame", None, self.load_target, join(path, "frame"), spec)
        mass = self.opt(entry, "mass", None, self.load_mass, join(path, "mass"), spec)
        return StaticLoad(target, mass, onset) if target is not None and mass is not None else None

    def load_mass(self, node: Node, path: str, spec: RobotSpec | None) -> float | None:
        """kg, or {hand_payload: k}: k times the robot's robot.yaml hand_payload (None if the robot is bad)."""
        if not isinstance(node, MappingNode):
            return self.num(node, path, "loads.mass")
        entry = self.mapping(node, path, ("hand_payload",), ("hand_payload",))
        pk = join(path, "hand_payload")
        k = self.opt(entry, "hand_payload", None, self.num, pk, "loads.mass.hand_payload")
        if k is None or spec is None:  # a problem is noted (the factor's, or the robot's)
            return None
        if spec.hand_payload is None:
            self.fail(
                entry["hand_payload"], pk,
                f"robot {spec.name} states no hand_payload: {spec.path} lacks the key "
                "(the load per hand in kg, model/spec.py); add it there or give the mass in kg",
            )  # fmt: skip
        mass = k * spec.hand_payload
        lim = LIMITS["loads.mass"]
        if not 0.0 < mass <= MAX_MASS:
            self.fail(
                entry["hand_payload"], pk,
                f"{k:g} x robot {spec.name}'s hand_payload {spec.hand_payload:g} kg = {mass:g} kg "
                f"is outside the range of a load ({lim.describe('mass')})",
            )  # fmt: skip
        return mass

    def pushes(self, node: Node, spec: RobotSpec | None, duration: float | None) -> tuple[Push, ...]:
        out = []
        for i, item in enumerate(
            self.sequence(node, "pushes", "{frame, force | impulse, start, duration} mappings")
        ):
            push = self.attempt(None, self.push, item, join("pushes", i), spec, duration)
            if push is not None:
                out.append(push)
        return tuple(out)

    def push(self, node: Node, path: str, spec: RobotSpec | None, duration: float | None) -> Push | None:
        entry = self.mapping(
            node, path, ("frame", "force", "impulse", "start", "duration"), ("frame", "start", "duration")
        )
        noted = len(self.problems)
        if ("force" in entry) == ("impulse" in entry):
            self.note(node, path, "give exactly one of force [N] or impulse [N·s]")
        target = self.opt(entry, "frame", None, self.load_target, join(path, "frame"), spec, (BASE,))
        start = self.opt(entry, "start", 0.0, self.num, join(path, "start"), "pushes.start")
        if "start" in entry:
            self.attempt(None, self.before_end, entry["start"], join(path, "start"), start, duration)
        length = self.opt(entry, "duration", 0.0, self.push_duration, join(path, "duration"))
        if len(self.problems) == noted and duration is not None and start + length > duration + 1e-9:
            self.note(
                entry["start"], join(path, "start"),
                f"the push ends at {start + length:g} s, after the run ({duration:g} s); the recovery "
                "is measured after its end",
            )  # fmt: skip
        impulse = None
        if "impulse" in entry:
            pi = join(path, "impulse")
            impulse = self.opt(entry, "impulse", None, self.vector, pi, 3, limits=LIMITS["pushes.impulse"])
            force = None if impulse is None or not length else tuple(j / length for j in impulse)
            lim = LIMITS["pushes.force"]
            if force is not None and lim.high is not None and max(map(abs, force)) > lim.high:
                self.note(
                    entry["impulse"], pi,
                    f"impulse / duration = {max(map(abs, force)):g} N exceeds the force bound "
                    f"({lim.describe('force')}); a longer duration spreads it",
                )  # fmt: skip
        else:
            pf = join(path, "force")
            force = self.opt(entry, "force", None, self.vector, pf, 3, limits=LIMITS["pushes.force"])
        if len(self.problems) > noted or target is None or force is None:
            return None
        return Push(target, force, start, length, impulse)  # type: ignore[arg-type]

    def push_duration(self, node: Node, path: str) -> float:
        """Whole control periods: the plant applies a push per period (plant/disturbances.Push)."""
        value = self.num(node, path, "pushes.duration")
        periods = value / CONTROL_DT
        if abs(periods - round(periods)) > 1e-6:
            self.fail(
                node, path,
                f"{value:g} s is not a whole number of control periods ({CONTROL_DT * 1e3:g} ms); "
                "the plant applies a push per period",
            )  # fmt: skip
        return value

    def contacts(
        self, node: Node, spec: RobotSpec | None, duration: float | None
    ) -> tuple[SupportContact, ...]:
        roles = tuple(spec.frames) if spec is not None else ROLES
        out = []
        for role, v in self.mapping(node, "contacts", roles, what="role").items():
            c = self.attempt(None, self.support_contact, v, join("contacts", role), role, duration)
            if c is not None:
                out.append(c)
        if out and len(out) == len(roles):
            self.fail(
                node, "contacts", f"every role ({', '.join(roles)}) is a contact; one must stay interacting"
            )
        return tuple(out)

    def support_contact(
        self, node: Node, path: str, role: str, duration: float | None
    ) -> SupportContact | None:
        e = self.mapping(node, path, (*_CONTACT_KEYS, *_SCHEDULE_KEYS), ("support",))
        noted = len(self.problems)

        def vec(entry: dict[str, Node], at: str, key: str, n: int, default: Any) -> Any:
            lim = LIMITS[f"contacts.support.{key}" if key in ("size", "offset") else f"contacts.{key}"]
            return self.opt(entry, key, default, self.vector, join(at, key), n, limits=lim)

        point = vec(e, path, "point", 3, (0.0, 0.0, 0.0))
        mu = self.opt(e, "mu", DEFAULT_MU, self.num, join(path, "mu"), "contacts.mu")
        f_min = self.opt(e, "f_min", DEFAULT_CONTACT_F_MIN, self.num, join(path, "f_min"), "contacts.f_min")
        f_des = self.opt(e, "f_des", 2.0 * f_min, self.num, join(path, "f_des"), "contacts.f_des")
        if "f_des" in e and len(self.problems) == noted and f_des < f_min:
            self.note(e["f_des"], join(path, "f_des"), f"{f_des:g} N is below f_min {f_min:g} N")
        q_diag = vec(e, path, "Q_diag", 6, POINT_Q_DIAG)
        box = None
        if "support" in e:
            ps = join(path, "support")
            sup = self.attempt({}, self.mapping, e["support"], ps, ("size", "offset"), ("size",))
            size = vec(sup, ps, "size", 3, None)
            offset = vec(sup, ps, "offset", 3, (0.0, 0.0, 0.0))
            box = SupportBox(size, offset) if size is not None else None
        if box is None or len(self.problems) > noted:
            return None
        schedule = self.schedule(e, path, f_des, duration)
        if len(self.problems) > noted:
            return None
        return SupportContact(role, point, mu, f_min, f_des, box, q_diag, **schedule)

    def schedule(
        self, e: dict[str, Node], path: str, f_des: float, duration: float | None
    ) -> dict[str, float | None]:
        """A support contact's engage, release, ramp, f_max and lift (experiment/transitions.py), each
        None if not given; the checks that relate them to each other and to the run."""
        noted = len(self.problems)
        got = {k: self.opt(e, k, None, self.num, join(path, k), f"contacts.{k}") for k in _SCHEDULE_KEYS}
        if len(self.problems) > noted:
            return got
        engage, release, ramp, f_max, lift = (got[k] for k in _SCHEDULE_KEYS)
        r = DEFAULT_RAMP if ramp is None else ramp
        if engage is None and release is None:
            for k in ("ramp", "lift"):
                if k in e:
                    self.note(e[k], join(path, k), "needs engage or release (the schedule it belongs to)")
        if lift is not None and release is None:
            self.note(e["lift"], join(path, "lift"), "needs release (the hand rises after it lets go)")
        if f_max is not None and f_max < f_des:
            self.note(e["f_max"], join(path, "f_max"), f"{f_max:g} N is below f_des {f_des:g} N")
        if (engage is not None or release is not None) and f_max is None:
            self.note(
                e.get("engage", e.get("release")), join(path, "f_max"),
                "required with engage or release: the ramps scale the bounds [f_min, f_max] of the "
                "hand's normal force, and without a cap the QP would load the hand in one tick",
            )  # fmt: skip
        if engage is not None and duration is not None and engage + r >= duration:
            self.note(
                e["engage"], join(path, "engage"),
                f"the load is ramped in until {engage + r:g} s, after the run ({duration:g} s)",
            )  # fmt: skip
        if release is not None:
            if engage is not None and release < engage + r:
                self.note(
                    e["release"], join(path, "release"),
                    f"{release:g} s is before the load is ramped in (engage + ramp = {engage + r:g} s)",
                )  # fmt: skip
            if duration is not None and release + r >= duration:
                self.note(
                    e["release"], join(path, "release"),
                    f"the hand leaves the support at release + ramp = {release + r:g} s, not before the "
                    f"end ({duration:g} s)",
                )  # fmt: skip
        return got

    def contact_roles(
        self, top: dict[str, Node], contacts: tuple[SupportContact, ...], refs: dict[str, Reference],
        evaluate: tuple[str, ...],
    ) -> None:  # fmt: skip
        """A contact role leaves the interaction task: no moving reference, no evaluated error, unless
        it is scheduled: before `engage` its reference moves it (onto the support), and its error is a
        column (the error to that reference, which the hand follows before engage and after release)."""
        for c in contacts:
            ref = refs.get(c.role, Reference())
            moving = (ref.position.kind, ref.orientation.kind) != ("constant", "constant")
            if moving and c.engage is None:
                self.note(
                    top["references"], join("references", c.role),
                    f"{c.role} is a support contact (contacts.{c.role}): the support holds it, it takes "
                    f"no reference trajectory (unless it reaches the support: contacts.{c.role}.engage)",
                )  # fmt: skip
            for q in evaluate:
                if q.startswith(f"{c.role}_") and not c.scheduled:
                    self.note(
                        top["evaluate"], "evaluate",
                        f"{q}: {c.role} is a support contact (contacts.{c.role}), not an interaction task",
                    )  # fmt: skip

    def claims(self, node: Node, evaluate: tuple[str, ...]) -> tuple[Claim, ...]:
        """A claim may name variants the file does not run (then `hwbc compare` says `not run`)."""
        out = []
        for i, item in enumerate(
            self.sequence(node, "claims", f"mappings with keys {', '.join(_CLAIM_KEYS)}")
        ):
            claim = self.attempt(None, self.claim, item, join("claims", i), evaluate)
            if claim is not None:
                out.append(claim)
        return tuple(out)

    def claim(self, node: Node, p: str, evaluate: tuple[str, ...]) -> Claim | None:
        e = self.mapping(node, p, _CLAIM_KEYS, _CLAIM_KEYS)
        noted = len(self.problems)
        bounds = self.opt(e, "bounds", (0.0, 0.0), self.vector, join(p, "bounds"), 2, limits=LIMITS["bounds"])
        low, high = bounds
        if len(self.problems) == noted and low > high:
            self.note(e["bounds"], join(p, "bounds"), f"low {low:g} is above high {high:g}")
        claim = Claim(
            text=self.opt(e, "text", "", self.string, join(p, "text")),
            quantity=self.opt(e, "quantity", "", self.string, join(p, "quantity"), evaluate),
            statistic=self.opt(e, "statistic", "", self.string, join(p, "statistic"), STATISTICS),
            subject=self.opt(e, "subject", (), self.names, join(p, "subject"), VARIANTS),
            others=self.opt(e, "others", (), self.names, join(p, "others"), VARIANTS),
            low=low,
            high=high,
        )
        if len(self.problems) == noted and claim.quantity in PER_RUN and claim.statistic != "peak":
            self.note(
                e["statistic"], join(p, "statistic"),
                f"{claim.quantity} is one number per run (summary.csv's peak column): use statistic: peak",
            )  # fmt: skip
        return claim if len(self.problems) == noted else None

    def plant(self, node: Node, spec: RobotSpec | None) -> PlantParams:
        sections: dict[str, Any] = {
            "model_error": ModelMismatch(),
            "torque": TorqueInterface(),
            "sensing": Sensing(),
        }
        base = PlantParams()
        changes: dict[str, Any] = {}
        for key, v in self.mapping(node, "plant", [f.name for f in fields(base)]).items():
            p = join("plant", key)
            if key in sections:
                changes[key] = self.attempt(sections[key], self.plant_section, v, p, sections[key], spec)
            else:
                changes[key] = self.attempt(getattr(base, key), self.num, v, p, p)
        return replace(base, **changes)

    def plant_section(self, node: Node, path: str, default: Any, spec: RobotSpec | None) -> Any:
        """plant.model_error, plant.torque or plant.sensing: `default` with the file's values."""
        values: dict[str, Any] = {}
        for k, x in self.mapping(node, path, [f.name for f in fields(default)]).items():
            p = join(path, k)
            if k in ("seed", "delay"):
                values[k] = self.attempt(getattr(default, k), self.integer, x, p, LIMITS[k])
            elif k == "bodies":
                values[k] = self.attempt({}, self.body_factors, x, p, spec)
            else:
                values[k] = self.attempt(getattr(default, k), self.plant_number, x, p)
        return replace(default, **values)

    def plant_number(self, node: Node, path: str) -> float:
        value = self.num(node, path, path)
        if path.endswith("_quantum") and 0.0 < value < MIN_QUANTUM:
            lim = LIMITS[path]
            self.fail(
                node,
                path,
                f"{value:g} must be 0 (off) or >= {MIN_QUANTUM:g} "
                f"({MIN_QUANTUM:g} <= {field_name(path)} <= {lim.high:g} {lim.unit}; {lim.why})",
            )
        return value

    def integer(self, node: Node, path: str, limits: Limits) -> int:
        value = self.within(node, path, limits)
        if value != int(value):
            self.fail(node, path, f"{value:g} must be a whole number ({limits.describe(field_name(path))})")
        return int(value)

    def mjcf_names(self, node: Node, path: str, spec: RobotSpec) -> dict[str, tuple[str, ...]]:
        try:
            return spec.mjcf_names
        except ModelError as e:
            self.fail(node, path, str(e))

    def body_factors(self, node: Node, path: str, spec: RobotSpec | None) -> dict[str, float]:
        if not isinstance(node, MappingNode):
            self.fail(node, path, "expected a mapping body name: factor")
        if spec is None:  # the robot is bad (noted): check the factors only
            bodies: tuple[str, ...] = tuple(str(k.value) for k, _ in node.value)
        else:
            bodies = self.mjcf_names(node, path, spec)["body"]
        what = "body of robot " + (spec.name if spec is not None else "?")
        out = {}
        for name, x in self.mapping(node, path, bodies, what=what).items():
            factor = self.attempt(None, self.num, x, join(path, name), "plant.model_error.bodies")
            if factor is not None:
                out[name] = factor
        return out

    def load_target(self, node: Node, path: str, spec: RobotSpec | None, extra: tuple[str, ...] = ()) -> str:
        """A role or contact name of the robot, or a site or body of its robot file (or one of `extra`)."""
        target = self.string(node, path)
        if spec is None or target in extra:  # the robot is bad (noted), or a name the caller knows
            return target
        named = (*spec.frames, *spec.contacts.names, *extra)
        names = self.mjcf_names(node, path, spec)
        if target not in named and target not in names["site"] + names["body"]:
            self.fail(
                node,
                path,
                f"{target[:40]!r} is not a role ({', '.join(named)}), site or body of robot {spec.name}",
            )
        return target

    def controller(self, node: Node | None, spec: RobotSpec | None) -> ControllerParams:
        """The robot's defaults (control.params.for_robot) with the file's `controller` overrides."""
        defaults = for_robot(spec) if spec is not None else ControllerParams()
        if node is None:
            return defaults
        keys = (
            *_CHOICES,
            "soft_order",
            "soft_weight_base",
            "posture_damping_reg",
            "arm_damping_floor",
            "gains",
            "contact",
        )
        noted = len(self.problems)
        entries = self.mapping(node, "controller", keys)
        changes: dict[str, Any] = {}
        for key, v in entries.items():
            changes[key] = self.attempt(getattr(defaults, key), self.controller_value, v, key, defaults)
        params = replace(defaults, **changes)
        if len(self.problems) == noted and params.friction == "cone" and params.qp_backend != "clarabel":
            self.fail(
                entries["friction"], "controller.friction",
                f"'cone' (the exact friction cone, a second-order cone) needs qp_backend: clarabel, "
                f"not {params.qp_backend} (or use friction: pyramid)",
            )  # fmt: skip
        return params

    def controller_value(self, v: Node, key: str, defaults: ControllerParams) -> Any:
        p = join("controller", key)
        if key in _CHOICES:
            return self.string(v, p, _CHOICES[key])
        if key == "soft_order":
            order = self.names(v, p, SOFT_TASKS)
            if len(order) != len(SOFT_TASKS):
                self.fail(v, p, f"must list each of {', '.join(SOFT_TASKS)} exactly once")
            return order
        if key == "gains":  # damping (D_*, B_*) may be zero, stiffness must be positive
            damping = lambda f: LIMITS["damping" if f.startswith(("D_", "B_")) else "stiffness"]  # noqa: E731
            return self.overrides(v, p, defaults.gains, damping)
        if key == "contact":
            return self.overrides(v, p, defaults.contact, lambda f: LIMITS[join(p, f)])
        return self.num(v, p, p)  # soft_weight_base, posture_damping_reg, arm_damping_floor
