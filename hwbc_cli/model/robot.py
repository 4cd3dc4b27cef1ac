"""RobotSpec + the engines: one robot file → pinocchio model (controller) + MuJoCo model (plant).

The spec (spec.py) names the robot file (loaded unchanged by both engines), the MuJoCo-only scene
(floor, options, motors, neck locks), the frames by role, the default contact set, the torque
limits, the locked joints and the standing posture. Frames are addressed by role or contact name
everywhere after this module (`Robot.frame_ids`), never by the robot's own site names.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from hwbc_cli.errors import ModelError
from hwbc_cli.model.contacts import ContactSet
from hwbc_cli.model.spec import RobotSpec, available_robots, check_mjcf_names, load_spec, robots_dir
from hwbc_cli.model.state import StateMap

__all__ = ["Robot", "available_robots", "load_robot", "robots_dir", "straight_height"]


@dataclass(frozen=True, eq=False)
class Robot:
    """Everything both engines need about one robot. Joint arrays are in pinocchio order."""

    spec: RobotSpec
    model: pin.Model  # pinocchio, locked joints removed
    mj_model: mujoco.MjModel  # the scene (robot + floor + motors)
    state_map: StateMap
    contacts: ContactSet  # the default contact set (the soles)
    hands: tuple[str, ...]  # the interaction roles (spec.frames), in the file's order
    frame_ids: dict[
        str, int
    ]  # pinocchio frame ids by name: the contacts, then the hands (controller relies on it)
    frame_support: np.ndarray  # (len(frame_ids), nv) bool: the velocities that move each frame
    site_ids: dict[str, int]  # MuJoCo site ids, same keys as frame_ids
    tau_max: np.ndarray  # (n,)
    q_range: np.ndarray  # (n, 2) joint position limits [rad] of the MJCF (±inf where a joint is unlimited)
    q_stand: np.ndarray  # pinocchio q: standing posture, contact frames (soles) on z = 0
    mass: float

    @property
    def name(self) -> str:
        return self.spec.name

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


def load_robot(name: str, root: Path | None = None) -> Robot:
    """Load robots/<name>/. Unknown robot, frame or joint names are errors that list what exists;
    every problem of the folder is a one-line ModelError naming robot.yaml's file:line and field."""
    spec = load_spec(name, root)
    check_mjcf_names(spec)  # the names first: their messages are clearer than the engines'
    model = _controller_model(spec)
    mj_model = _scene_model(spec)
    _check_scene_locks(spec, mj_model)
    try:
        state_map = StateMap.build(model, mj_model)
    except ModelError as exc:
        raise ModelError(f"{spec.where('scene_file')}: {spec.scene_file.name}: {exc}") from None
    frames = {c.name: (c.frame, f"contacts.{c.name}.frame") for c in spec.contacts}
    frames |= {role: (site, f"frames.{role}") for role, site in spec.frames.items()}
    frame_ids, site_ids = _frames(spec, model, mj_model, frames)
    q_range = _joint_ranges(mj_model, state_map.joint_names)
    q = _standing(spec, model, state_map.joint_names, [frame_ids[c] for c in spec.contacts.names], q_range)
    mass = float(pin.computeTotalMass(model))
    _check_min_forces(spec, mass * float(np.linalg.norm(model.gravity.linear)))
    return Robot(
        spec=spec,
        model=model,
        mj_model=mj_model,
        state_map=state_map,
        contacts=spec.contacts,
        hands=tuple(spec.frames),
        frame_ids=frame_ids,
        frame_support=frame_support(model, list(frame_ids.values())),
        site_ids=site_ids,
        tau_max=_torque_limits(spec, state_map.joint_names),
        q_range=q_range,
        q_stand=q,
        mass=mass,
    )


def _one_line(exc: BaseException) -> str:
    """An engine's (often multi-line) error message as one line."""
    return "; ".join(line.strip() for line in str(exc).splitlines() if line.strip()) or type(exc).__name__


def _scene_model(spec: RobotSpec) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_path(str(spec.scene_file))
    except ValueError as exc:  # MuJoCo's parse and compile errors
        raise ModelError(
            f"{spec.where('scene_file')}: MuJoCo cannot load {spec.scene_file.name}: {_one_line(exc)}"
        ) from None


def _check_scene_locks(spec: RobotSpec, mj_model: mujoco.MjModel) -> None:
    """The plant holds exactly the joints the controller's model fixes, at the same values: each
    locked joint has an active joint equality in the scene (polycoef = (value, 0, ...)), and the scene
    locks no other joint. Else MuJoCo would let a joint swing that the controller assumes fixed."""
    held: dict[str, float] = {}
    for e in range(mj_model.neq):
        if (
            mj_model.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT
            or not mj_model.eq_active0[e]
            or mj_model.eq_obj2id[e] >= 0
        ):
            continue
        name = mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_JOINT, int(mj_model.eq_obj1id[e]))
        coef = mj_model.eq_data[e][:5]
        if name is not None and not coef[1:].any():
            held[name] = float(coef[0])
    for joint, value in spec.locked_joints.items():
        where = spec.where(f"locked_joints.{joint}")
        if joint not in held:
            raise ModelError(
                f"{where}: {spec.scene_file.name} does not hold it (add "
                f'<equality><joint joint1="{joint}" polycoef="{value:g} 0 0 0 0"/></equality>)'
            )
        if abs(held[joint] - value) > 1e-12:
            raise ModelError(
                f"{where}: {value:g} rad, but {spec.scene_file.name} holds it at {held[joint]:g}"
            )
    if extra := sorted(set(held) - set(spec.locked_joints)):
        raise ModelError(
            f"{spec.where('locked_joints')}: {spec.scene_file.name} also holds {', '.join(extra)} fixed; "
            "lock it here too, or free it there"
        )


def _check_min_forces(spec: RobotSpec, weight: float) -> None:
    """Standing, the contacts carry the weight: their minimum normal forces must add up to less."""
    total = sum(c.f_min for c in spec.contacts)
    if total >= weight:
        worst = max(spec.contacts, key=lambda c: c.f_min)
        raise ModelError(
            f"{spec.where(f'contacts.{worst.name}.f_min')}: the contacts' f_min add up to {total:g} N, "
            f"not less than the robot's weight {weight:.1f} N (they could never all be met standing)"
        )


def _controller_model(spec: RobotSpec) -> pin.Model:
    """The pinocchio model of the robot file with the locked joints fixed at their values."""
    try:
        full = pin.buildModelFromMJCF(str(spec.robot_file))
    except (RuntimeError, ValueError) as exc:
        raise ModelError(
            f"{spec.where('robot_file')}: pinocchio cannot load {spec.robot_file.name}: {_one_line(exc)}"
        ) from None
    locked = spec.locked_joints
    for j in locked:
        if not full.existJointName(j):
            raise ModelError(f"{spec.where(f'locked_joints.{j}')}: no joint '{j}' in {spec.robot_file.name}")
    q_ref = pin.neutral(full)
    for j, val in locked.items():
        q_ref[full.joints[full.getJointId(j)].idx_q] = val
    return pin.buildReducedModel(full, [full.getJointId(j) for j in locked], q_ref) if locked else full


def _frames(
    spec: RobotSpec, model: pin.Model, mj_model: mujoco.MjModel, frames: dict[str, tuple[str, str]]
) -> tuple[dict[str, int], dict[str, int]]:
    """Pinocchio frame ids and MuJoCo site ids of {key: (site name, field path)}."""
    frame_ids, site_ids = {}, {}
    for key, (site, path) in frames.items():
        sid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_SITE, site)
        if not model.existFrame(site) or sid < 0:
            ops = [f.name for f in model.frames if f.type == pin.FrameType.OP_FRAME]
            raise ModelError(f"{spec.where(path)}: no site '{site}' (sites: {', '.join(ops)})")
        frame_ids[key], site_ids[key] = model.getFrameId(site), sid
    return frame_ids, site_ids


def _torque_limits(spec: RobotSpec, names: tuple[str, ...]) -> np.ndarray:
    limits = spec.torque_limits
    missing, unknown = [j for j in names if j not in limits], [j for j in limits if j not in names]
    if missing or unknown:
        raise ModelError(
            f"{spec.where('torque_limits')}: one limit per actuated joint; missing {missing}, unknown {unknown}"
        )
    return np.array([limits[j] for j in names])


def _joint_ranges(mj_model: mujoco.MjModel, names: tuple[str, ...]) -> np.ndarray:
    out = np.full((len(names), 2), [-np.inf, np.inf])
    for k, name in enumerate(names):
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if mj_model.jnt_limited[jid]:
            out[k] = mj_model.jnt_range[jid]
    return out


def _standing(
    spec: RobotSpec, model: pin.Model, names: tuple[str, ...], contact_frames: list[int], q_range: np.ndarray
) -> np.ndarray:
    """Pinocchio q of the standing posture with the contact frames (soles) at mean height z = 0."""
    posture = spec.standing_posture
    bad = [j for j in posture if j not in names]
    if bad:
        raise ModelError(
            f"{spec.where('standing_posture')}: unknown joints {bad} (joints: {', '.join(names)})"
        )
    for j, value in posture.items():
        lo, hi = q_range[names.index(j)]
        if not lo <= value <= hi:
            raise ModelError(
                f"{spec.where(f'standing_posture.{j}')}: {value:g} rad is outside the joint's range "
                f"[{lo:g}, {hi:g}] in {spec.robot_file.name}"
            )
    q = pin.neutral(model)
    q[7:] = [posture.get(j, 0.0) for j in names]
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    q[2] -= float(np.mean([data.oMf[f].translation[2] for f in contact_frames]))
    return q


def frame_support(model: pin.Model, frame_ids: list[int]) -> np.ndarray:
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
    soles = [d.site_xpos[robot.site_ids[c]][2] for c in robot.contacts.names]
    return top - float(min(soles))
