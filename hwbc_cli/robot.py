"""Load robots/<name>/: one robot file → pinocchio model (controller) + MuJoCo model (plant).

robot.yaml names the robot file (loaded unchanged by both engines), the MuJoCo-only scene
(floor, options, motors, neck locks), the sole and hand frames, the CoP rectangle, the torque
limits, the locked joints and the standing posture.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import yaml

from .errors import ModelError
from .state import StateMap

REQUIRED_KEYS = (
    "name", "robot_file", "scene_file", "base_body", "feet", "hands",
    "contact_rectangle", "locked_joints", "torque_limits", "standing_posture",
)  # fmt: skip
OPTIONAL_KEYS = ("description",)


def robots_dir() -> Path:
    """robots/ of this checkout, or $HWBC_ROBOTS."""
    env = os.environ.get("HWBC_ROBOTS")
    return Path(env) if env else Path(__file__).resolve().parent.parent / "robots"


def available_robots(root: Path | None = None) -> list[str]:
    root = root or robots_dir()
    return sorted(p.parent.name for p in root.glob("*/robot.yaml"))


@dataclass(frozen=True)
class Robot:
    """Everything both engines need about one robot. Joint arrays are in pinocchio order."""

    name: str
    folder: Path
    model: pin.Model  # pinocchio, locked joints removed
    mj_model: mujoco.MjModel  # the scene (robot + floor + motors)
    state_map: StateMap
    feet: dict[str, str]  # side → sole frame name
    hands: dict[str, str]  # side → hand frame name
    frame_ids: dict[str, int]  # pinocchio frame ids: the soles, then the hands (controller relies on it)
    frame_support: np.ndarray  # (len(frame_ids), nv) bool: the velocities that move each frame
    site_ids: dict[str, int]  # MuJoCo site ids of soles and hands
    contact_rectangle: tuple[float, float, float, float]  # x_min, x_max, y_min, y_max
    tau_max: np.ndarray  # (n,)
    q_stand: np.ndarray  # pinocchio q: standing posture, soles on z = 0
    theta_stand: np.ndarray  # (n,)
    mass: float

    @property
    def n(self) -> int:
        return self.model.nv - 6

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.state_map.joint_names

    def standing_mj_state(self) -> tuple[np.ndarray, np.ndarray]:
        qpos = self.mj_model.qpos0.copy()
        qvel = np.zeros(self.mj_model.nv)
        self.state_map.to_mj(self.q_stand, np.zeros(self.model.nv), qpos, qvel)
        return qpos, qvel


def _fail(path: Path, msg: str) -> ModelError:
    return ModelError(f"{path}: {msg}")


def load_robot(name: str, root: Path | None = None) -> Robot:
    """Load robots/<name>/. Unknown robot or frame names are errors that list what exists."""
    root = root or robots_dir()
    folder = root / name
    spec_path = folder / "robot.yaml"
    if not spec_path.is_file():
        known = ", ".join(available_robots(root)) or "none"
        raise ModelError(f"unknown robot '{name}' (robots in {root}: {known})")
    try:
        spec = yaml.safe_load(spec_path.read_text())
    except yaml.YAMLError as exc:
        raise _fail(spec_path, f"malformed YAML: {exc}") from None
    if not isinstance(spec, dict):
        raise _fail(spec_path, "top level must be a mapping")
    missing = [k for k in REQUIRED_KEYS if k not in spec]
    unknown = [k for k in spec if k not in REQUIRED_KEYS + OPTIONAL_KEYS]
    if missing or unknown:
        raise _fail(spec_path, f"missing keys {missing}, unknown keys {unknown}")

    full = pin.buildModelFromMJCF(str(folder / spec["robot_file"]))
    locked = dict(spec["locked_joints"] or {})
    for j in locked:
        if not full.existJointName(j):
            raise _fail(spec_path, f"locked_joints: no joint '{j}' in {spec['robot_file']}")
    q_ref = pin.neutral(full)
    for j, val in locked.items():
        q_ref[full.joints[full.getJointId(j)].idx_q] = val
    model = pin.buildReducedModel(full, [full.getJointId(j) for j in locked], q_ref) if locked else full

    mj_model = mujoco.MjModel.from_xml_path(str(folder / spec["scene_file"]))
    state_map = StateMap.build(model, mj_model)
    names = state_map.joint_names

    frames: dict[str, int] = {}
    sites: dict[str, int] = {}
    for group in ("feet", "hands"):
        for side, fname in spec[group].items():
            if not model.existFrame(fname):
                ops = [f.name for f in model.frames if f.type == pin.FrameType.OP_FRAME]
                raise _fail(spec_path, f"{group}.{side}: no frame '{fname}' (sites: {', '.join(ops)})")
            frames[fname] = model.getFrameId(fname)
            sites[fname] = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_SITE, fname)

    limits = spec["torque_limits"]
    missing_tau = [j for j in names if j not in limits]
    if missing_tau:
        raise _fail(spec_path, f"torque_limits: missing for {missing_tau}")
    tau_max = np.array([float(limits[j]) for j in names])

    posture = spec["standing_posture"] or {}
    bad = [j for j in posture if j not in names]
    if bad:
        raise _fail(spec_path, f"standing_posture: unknown joints {bad} (joints: {', '.join(names)})")
    theta = np.array([float(posture.get(j, 0.0)) for j in names])
    q = pin.neutral(model)
    q[7:] = theta
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    sole_z = [data.oMf[frames[f]].translation[2] for f in spec["feet"].values()]
    q[2] -= float(np.mean(sole_z))  # soles on the floor

    rect = spec["contact_rectangle"]
    return Robot(
        name=name,
        folder=folder,
        model=model,
        mj_model=mj_model,
        state_map=state_map,
        feet=dict(spec["feet"]),
        hands=dict(spec["hands"]),
        frame_ids=frames,
        frame_support=_support(model, list(frames.values())),
        site_ids=sites,
        contact_rectangle=(rect["x"][0], rect["x"][1], rect["y"][0], rect["y"][1]),
        tau_max=tau_max,
        q_stand=q,
        theta_stand=theta,
        mass=float(pin.computeTotalMass(model)),
    )


def _support(model: pin.Model, frame_ids: list[int]) -> np.ndarray:
    """Per frame, the entries of v of the joints between the root and the frame (its Jacobian is
    zero in every other column)."""
    out = np.zeros((len(frame_ids), model.nv), dtype=bool)
    for k, fid in enumerate(frame_ids):
        for jid in model.supports[model.frames[fid].parentJoint]:
            if jid > 0:
                joint = model.joints[jid]
                out[k, joint.idx_v : joint.idx_v + joint.nv] = True
    return out


def _geom_top(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> float:
    """Highest z of geom g (boxes, spheres, capsules, cylinders)."""
    size, R, kind = m.geom_size[g], d.geom_xmat[g].reshape(3, 3), m.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        half = float(np.abs(R[2]) @ size)
    elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        half = float(size[0])
    elif kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        cap = size[0] if kind == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0
        half = float(abs(R[2, 2]) * size[1] + cap + size[0] * np.hypot(R[2, 0], R[2, 1]))
    else:
        half = float(m.geom_rbound[g])
    return float(d.geom_xpos[g][2]) + half


def straight_height(robot: Robot) -> float:
    """Height of the robot with every joint at zero: top of the highest geom above the soles."""
    m = robot.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    top = max(_geom_top(m, d, g) for g in range(m.ngeom) if m.geom_bodyid[g] != 0)
    soles = [d.site_xpos[robot.site_ids[f]][2] for f in robot.feet.values()]
    return top - float(min(soles))
