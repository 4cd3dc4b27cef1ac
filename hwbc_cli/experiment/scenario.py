"""Scenario files: YAML -> frozen dataclasses, validated strictly at the edge.

Schema (keys marked * are required; every other key is optional; unknown keys are errors)::

    name*: com_step                 # results/<name>/: a letter or _, then letters, digits, _ or -
    paper: "Fig. 3 (simulation)"    # free text, default ""
    description: ...                # free text, default ""
    robot*: toro                    # a folder <robots_dir>/<robot>/ holding robot.yaml (`hwbc run --robot` replaces it)
    variants: [int_over_com, com_over_int, hro]   # distinct names of params.VARIANTS, default all
    settle_time: 2.0                # s >= 0, default 2.0: standing before t = 0; references captured then
    duration*: 8.0                  # s > 0 after t = 0
    evaluate*: [hand_r_pos_err]     # distinct names of quantities.QUANTITIES
    steady_state_window: 1.0        # s, 0 < window <= duration, default 1.0
    references:                     # keys: com or an interaction role of the robot (robot.yaml `frames`)
      <frame>: {position: TRAJ, orientation: TRAJ}  # each default {kind: constant}
    loads:                          # static masses (plant/disturbances.StaticLoad); the plant feels them, the controller not
      - {frame*: hand_r, mass*: 5.0, onset: 1.0}    # a role, contact, site or body of the robot; kg > 0; s >= 0, default 0
    controller:                     # overrides of params.ControllerParams (defaults: the robot's, else Table II)
      com_damping_z: damped         # params.COM_DAMPING_Z
      qp_backend: qpoases           # params.QP_BACKENDS
      friction: pyramid             # params.FRICTION_MODELS
      soft_order: [pose, int, com]  # a permutation of params.SOFT_TASKS
      soft_weight_base: 1.0e4       # > 0, <= 1e6 (the weights are its powers)
      posture_damping_reg: 0.1      # 0 .. 10; 0 = the paper's exact projection of the posture damping
      gains: {K_c: [1500, 1500, 3000], K_pose: 10}  # fields of params.Gains, 3-lists or scalars as there;
                                                    # stiffness > 0, damping (D_*, B_*) >= 0, all <= 1e6
      contact: {f_min: 50, mu: 0.4, Q_diag: [6 numbers]}  # f_min >= 0, mu > 0 (on every contact; default: the
                                                          # robot's per contact), Q_diag > 0
    claims:                         # what the paper says, checked by `hwbc compare` (results/claims.py)
      - text*: "CoM-over-Int best in CoM position error"   # the paper's words
        quantity*: com_pos_err      # one of `evaluate`
        statistic*: rms             # peak | rms | steady_state
        subject*: [com_over_int]    # ratio = max(stat of subject) / min(stat of others); variants listed above
        others*: [hro, int_over_com]
        bounds*: [0, 1.0]           # holds if low <= ratio <= high (0 <= low <= high)
    plant:                          # plant/params.PlantParams: MuJoCo-only, unknown to the controller; all off by default
      joint_damping: 0.0            # N·m·s/rad >= 0 on every actuated joint (viscous)
      joint_friction: 0.0           # N·m >= 0 (Coulomb: MuJoCo frictionloss)
      joint_armature: 0.0           # kg·m² >= 0 added on every actuated joint
      model_error: {seed: 0, mass: 0.05, com: 0.005, inertia: 0.05, bodies: {torso: 1.1}}
                                    # relative std, m, relative std (per body, seeded); bodies: name -> factor > 0
      torque: {lag: 0.002, delay: 1, noise: 0.1, seed: 0}   # s, control periods, N·m std
      sensing: {q_noise: 1.0e-4, v_noise: 1.0e-3, q_quantum: 0, v_quantum: 0, base_noise: 1.0e-3, delay: 1, seed: 0}
                                    # rad, rad/s, rad, rad/s, rad (std per axis), control periods

TRAJ, an offset from the pose captured at t = 0 (trajectories.py turns it into a function of time)::

    {kind: constant}
    {kind: step, time*: 1.0, offset*: [0, 0, 0.05]}             # position [m]
    {kind: step, time*: 1.0, axis*: [1, 0, 0], angle_deg*: 10}  # orientation (world-frame axis)
    {kind: ramped_sine, direction*: [0, 0, 1], amplitude*: 0.25, frequency*: 0.6,     # position [m]
     ramp_up*: 5, hold*: 5, ramp_down*: 5, start: 0.5, phase_deg: 0}
    {kind: ramped_sine, axis*: [1, 0, 0], amplitude_deg*: 12, ...same timing keys...}  # orientation

Times (time, start, onset) are >= 0 and before `duration`; amplitudes and frequency > 0; ramp_up, hold,
ramp_down >= 0 with a positive sum; axis and direction are non-zero and normalised here. Numbers must be
finite; integers are accepted for floats, and a plain 1e-3 (a string to YAML 1.1) is read as a number.
Every problem is a ScenarioError ``file:line: field.path: what is wrong (what is allowed)``.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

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
from hwbc_cli.errors import ModelError, ScenarioError
from hwbc_cli.experiment.quantities import QUANTITIES
from hwbc_cli.model.spec import RobotSpec, load_spec, robots_dir
from hwbc_cli.plant.disturbances import StaticLoad
from hwbc_cli.plant.params import ModelMismatch, PlantParams, Sensing, TorqueInterface
from hwbc_cli.yamlnodes import NodeReader, compose_file, join, show

MAX_BYTES = 1_000_000
MAX_GAIN = 1.0e6  # a gain (or soft-constraint weight base) above this is a typo, not an experiment
DEFAULT_SETTLE_TIME = 2.0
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
    "controller",
    "plant",
    "claims",
)
_CHOICES = {"com_damping_z": COM_DAMPING_Z, "qp_backend": QP_BACKENDS, "friction": FRICTION_MODELS}
_SINE_TIMING = ("frequency", "ramp_up", "hold", "ramp_down")
# (kind, rotational) -> (required keys, optional keys) besides `kind`
_TRAJ_KEYS = {
    ("constant", False): ((), ()),
    ("constant", True): ((), ()),
    ("step", False): (("time", "offset"), ()),
    ("step", True): (("time", "axis", "angle_deg"), ()),
    ("ramped_sine", False): (("direction", "amplitude", *_SINE_TIMING), ("start", "phase_deg")),
    ("ramped_sine", True): (("axis", "amplitude_deg", *_SINE_TIMING), ("start", "phase_deg")),
}
_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_-]{0,63}\Z")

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

    @property
    def disturbances(self) -> tuple[StaticLoad, ...]:
        """Everything the plant applies and the controller does not know (plant/disturbances.py)."""
        return self.loads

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
        }


def load_scenario(path: str | Path, robots: str | Path | None = None, robot: str | None = None) -> Scenario:
    """Read and validate one scenario file; every problem is a ScenarioError naming file, line and
    field. robots: the robots folder (default model.spec.robots_dir()); robot: use this robot instead
    of the file's (`--robot`), resolved and checked as if the file named it."""
    path, file = Path(path), str(path)
    root = compose_file(path, file, MAX_BYTES)
    if root is None:
        raise ScenarioError(f"{file}:1: (top level): the file is empty; expected keys {', '.join(_TOP_KEYS)}")
    return _Reader(file, Path(robots) if robots is not None else robots_dir(), robot).scenario(root, path)


def load_scenarios(
    paths: Iterable[str | Path], robots: str | Path | None = None, robot: str | None = None
) -> list[Scenario]:
    """Files as given, a directory as every *.yaml and *.yml in it (sorted); names must be unique
    across the batch."""
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted([*p.glob("*.yaml"), *p.glob("*.yml")])
            if not found:
                raise ScenarioError(f"{p}: directory holds no *.yaml or *.yml scenario files")
            files += found
        else:
            files.append(p)
    scenarios: list[Scenario] = []
    seen: dict[str, Path] = {}
    for f in files:
        s = load_scenario(f, robots, robot)
        if s.name in seen:
            raise ScenarioError(f"{f}: name: {s.name!r} is also the name of {seen[s.name]} (results collide)")
        seen[s.name] = f
        scenarios.append(s)
    return scenarios


def _plain(v: Any) -> Any:
    """Tuples -> lists, recursively, None entries of mappings dropped (defaults), so the result is
    YAML/JSON-safe and reads back as the same scenario."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items() if x is not None}
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return v


class _Reader(NodeReader):
    """Walks the composed node tree of a scenario file; every node keeps its line for the error message."""

    def __init__(self, file: str, robots_dir: Path, robot: str | None = None) -> None:
        super().__init__(file)
        self.robots_dir = robots_dir
        self.robot_override = robot

    # -- sections ------------------------------------------------------------------------------------------
    def scenario(self, root: Node, path: Path) -> Scenario:
        top = self.mapping(root, "", _TOP_KEYS, required=("name", "robot", "duration", "evaluate"))
        name = self.string(top["name"], "name")
        if not _NAME_RE.match(name):
            self.fail(
                top["name"],
                "name",
                f"{name[:40]!r} is not a simple identifier (a letter or _, then "
                "letters, digits, _ or -; at most 64 characters)",
            )
        spec = self.robot_spec(top["robot"])
        hands = tuple(spec.frames)
        duration = self.number(top["duration"], "duration", 0.0, strict=True)
        window = DEFAULT_STEADY_STATE_WINDOW
        if "steady_state_window" in top:
            window = self.number(top["steady_state_window"], "steady_state_window", 0.0, strict=True)
        if window > duration:
            self.fail(
                top.get("steady_state_window", top["duration"]),
                "steady_state_window",
                f"{window:g} s is longer than the duration {duration:g} s",
            )
        variants = self.names(top["variants"], "variants", VARIANTS) if "variants" in top else VARIANTS
        evaluate = self.names(top["evaluate"], "evaluate", tuple(QUANTITIES))
        frames = ("com", *hands)
        refs = {f: Reference() for f in frames}
        if "references" in top:
            for frame, node in self.mapping(top["references"], "references", frames, what="frame").items():
                p = join("references", frame)
                entry = self.mapping(node, p, ("position", "orientation"))
                refs[frame] = Reference(
                    *(
                        self.trajectory(entry[k], join(p, k), k == "orientation", duration)
                        if k in entry
                        else TrajectorySpec()
                        for k in ("position", "orientation")
                    )
                )
        return Scenario(
            path=path,
            name=name,
            paper=self.string(top["paper"], "paper") if "paper" in top else "",
            description=self.string(top["description"], "description") if "description" in top else "",
            robot=spec.name,
            variants=variants,
            settle_time=(
                self.number(top["settle_time"], "settle_time", 0.0)
                if "settle_time" in top
                else DEFAULT_SETTLE_TIME
            ),
            duration=duration,
            evaluate=evaluate,
            steady_state_window=window,
            references=refs,
            loads=self.loads(top["loads"], spec, duration) if "loads" in top else (),
            params=self.controller(top.get("controller"), spec),
            plant=self.plant(top["plant"], spec) if "plant" in top else PlantParams(),
            robot_digest=spec.digest,
            claims=self.claims(top["claims"], evaluate) if "claims" in top else (),
        )

    def robot_spec(self, node: Node) -> RobotSpec:
        """The spec of the file's robot, or of the --robot override (checked as if the file named it)."""
        name = self.string(node, "robot") if self.robot_override is None else self.robot_override
        where = "robot" if self.robot_override is None else f"robot (--robot {self.robot_override})"
        try:
            return load_spec(name, self.robots_dir)
        except ModelError as e:
            self.fail(node, where, str(e))

    def trajectory(self, node: Node, path: str, rotational: bool, duration: float) -> TrajectorySpec:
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
        for key, v in entries.items():
            p = join(path, key)
            if key in ("time", "start"):
                values[key] = self.number(v, p, 0.0)
                if values[key] >= duration:
                    self.fail(v, p, f"{values[key]:g} s is not before the end ({duration:g} s)")
            elif key in ("axis", "direction"):
                values[key] = self.vector(v, p, 3, unit=True)
            elif key == "offset":
                values[key] = self.vector(v, p, 3)
            elif key in ("angle_deg", "phase_deg"):
                values[key] = self.number(v, p)
            elif key in ("amplitude", "amplitude_deg", "frequency"):
                values[key] = self.number(v, p, 0.0, strict=True)
            elif key in ("ramp_up", "hold", "ramp_down"):
                values[key] = self.number(v, p, 0.0)
        if kind == "ramped_sine" and values["ramp_up"] + values["hold"] + values["ramp_down"] <= 0.0:
            self.fail(node, path, "ramp_up + hold + ramp_down must be > 0")
        return TrajectorySpec(kind=kind, **values)

    def loads(self, node: Node, spec: RobotSpec, duration: float) -> tuple[StaticLoad, ...]:
        out = []
        for i, item in enumerate(self.sequence(node, "loads", "{frame, mass, onset} mappings")):
            p = join("loads", i)
            entry = self.mapping(item, p, ("frame", "mass", "onset"), ("frame", "mass"))
            po = join(p, "onset")
            onset = self.number(entry["onset"], po, 0.0) if "onset" in entry else 0.0
            if onset >= duration:
                self.fail(entry["onset"], po, f"{onset:g} s is not before the end ({duration:g} s)")
            out.append(
                StaticLoad(
                    target=self.load_target(entry["frame"], join(p, "frame"), spec),
                    mass=self.number(entry["mass"], join(p, "mass"), 0.0, strict=True),
                    onset=onset,
                )
            )
        return tuple(out)

    def claims(self, node: Node, evaluate: tuple[str, ...]) -> tuple[Claim, ...]:
        """A claim may name variants the file does not run (then `hwbc compare` says `not run`)."""
        out = []
        for i, item in enumerate(
            self.sequence(node, "claims", f"mappings with keys {', '.join(_CLAIM_KEYS)}")
        ):
            p = join("claims", i)
            e = self.mapping(item, p, _CLAIM_KEYS, _CLAIM_KEYS)
            low, high = self.vector(e["bounds"], join(p, "bounds"), 2, 0.0)
            if low > high:
                self.fail(e["bounds"], join(p, "bounds"), f"low {low:g} is above high {high:g}")
            out.append(
                Claim(
                    text=self.string(e["text"], join(p, "text")),
                    quantity=self.string(e["quantity"], join(p, "quantity"), evaluate),
                    statistic=self.string(e["statistic"], join(p, "statistic"), STATISTICS),
                    subject=self.names(e["subject"], join(p, "subject"), VARIANTS),
                    others=self.names(e["others"], join(p, "others"), VARIANTS),
                    low=low,
                    high=high,
                )
            )
        return tuple(out)

    def plant(self, node: Node, spec: RobotSpec) -> PlantParams:
        sections: dict[str, Any] = {
            "model_error": ModelMismatch(),
            "torque": TorqueInterface(),
            "sensing": Sensing(),
        }
        base = PlantParams()
        keys = [f.name for f in fields(base)]
        changes: dict[str, Any] = {}
        for key, v in self.mapping(node, "plant", keys).items():
            p = join("plant", key)
            if key not in sections:
                changes[key] = self.number(v, p, 0.0)
                continue
            sub = self.mapping(v, p, [f.name for f in fields(sections[key])])
            values: dict[str, Any] = {}
            for k, x in sub.items():
                if k in ("seed", "delay"):
                    values[k] = self.integer(x, join(p, k))
                elif k == "bodies":
                    values[k] = self.body_factors(x, join(p, k), spec)
                else:
                    values[k] = self.number(x, join(p, k), 0.0, high=1.0 if key == "model_error" else None)
            changes[key] = replace(sections[key], **values)
        return replace(base, **changes)

    def integer(self, node: Node, path: str) -> int:
        value = self.number(node, path, 0.0)
        if value != int(value) or value > 1_000_000:
            self.fail(node, path, f"{value:g} must be a whole number from 0 to 1000000")
        return int(value)

    def body_factors(self, node: Node, path: str, spec: RobotSpec) -> dict[str, float]:
        bodies = spec.mjcf_names["body"]
        if not isinstance(node, MappingNode):
            self.fail(node, path, "expected a mapping body name: factor")
        return {
            name: self.number(x, join(path, name), 0.0, strict=True, high=10.0)
            for name, x in self.mapping(node, path, bodies, what="body of robot " + spec.name).items()
        }

    def load_target(self, node: Node, path: str, spec: RobotSpec) -> str:
        """A role or contact name of the robot, or a site or body of its robot file."""
        target = self.string(node, path)
        named = (*spec.frames, *spec.contacts.names)
        if target not in named and target not in spec.mjcf_names["site"] + spec.mjcf_names["body"]:
            self.fail(
                node,
                path,
                f"{target[:40]!r} is not a role ({', '.join(named)}), site or body of robot {spec.name}",
            )
        return target

    def controller(self, node: Node | None, spec: RobotSpec) -> ControllerParams:
        """The robot's defaults (control.params.for_robot) with the file's `controller` overrides."""
        defaults = for_robot(spec)
        if node is None:
            return defaults
        keys = (*_CHOICES, "soft_order", "soft_weight_base", "posture_damping_reg", "gains", "contact")
        entries = self.mapping(node, "controller", keys)
        changes: dict[str, Any] = {}
        for key, v in entries.items():
            p = join("controller", key)
            if key in _CHOICES:
                changes[key] = self.string(v, p, _CHOICES[key])
            elif key == "soft_order":
                changes[key] = self.names(v, p, SOFT_TASKS)
                if len(changes[key]) != len(SOFT_TASKS):
                    self.fail(v, p, f"must list each of {', '.join(SOFT_TASKS)} exactly once")
            elif key == "soft_weight_base":
                changes[key] = self.number(v, p, 0.0, strict=True, high=MAX_GAIN)
            elif key == "posture_damping_reg":
                changes[key] = self.number(v, p, 0.0, high=10.0)
            elif key == "gains":  # damping (D_*, B_*) may be zero, stiffness must be positive
                strict = lambda f: not f.startswith(("D_", "B_"))  # noqa: E731
                changes[key] = self.overrides(v, p, defaults.gains, strict, high=MAX_GAIN)
            elif key == "contact":
                changes[key] = self.overrides(v, p, defaults.contact, lambda f: f != "f_min")
        params = replace(defaults, **changes)
        if params.friction == "cone" and params.qp_backend != "clarabel":
            self.fail(
                entries["friction"], "controller.friction",
                f"'cone' (the exact friction cone, a second-order cone) needs qp_backend: clarabel, "
                f"not {params.qp_backend} (or use friction: pyramid)",
            )  # fmt: skip
        return params
