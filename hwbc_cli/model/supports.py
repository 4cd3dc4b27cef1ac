"""Support contacts: a hand resting on a fixed support (a table top) as a balancing contact (ψ = 3).

A scenario names them (experiment/scenario.py `contacts:`); `with_supports` turns a robot into the
same robot with, per support contact,

- a contact frame on the hand: at the given point (an offset from the role frame's origin, in world
  axes at the standing pose, so a scenario reads alike on every robot), with world-aligned axes there (z up: the support's normal), added to both engines (a pinocchio OP_FRAME and a
  MuJoCo site on the same body, so they agree like every other frame);
- a point contact in its ContactSet (model/contacts.py: force only, x = y = (0, 0); `floor=False`, so
  the fall check leaves it out; its own mu, f_min, f_des and QP weights), after the robot's soles;
- the role removed from the interaction roles (`Robot.hands`): the hand is balancing now, not
  interacting (Table I with a hand contact: README "Multi-contact");
- in the MuJoCo scene only: a small sphere (a pad, PAD_RADIUS) on the hand whose lowest point is the
  contact point at the standing pose, and a box (the support) whose top face's centre sits at the
  contact point plus `offset`. Pad and box collide only with each other (their own collision bit):
  the hand's box geometry and the feet never touch the support, so the contact is exactly one point,
  where the controller's point-contact model puts it. The body's explicit inertial keeps the pad
  massless (MuJoCo takes inertia from geoms only for bodies without one; checked).

Why a point contact and not a palm rectangle: the robots' hands are boxes that meet a horizontal
surface at an edge at their standing posture (TORO's palm face is ~26 deg off horizontal), so a flat
palm with a CoP rectangle would be a model of a contact the plant does not make.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np
import pinocchio as pin

from hwbc_cli.errors import ModelError
from hwbc_cli.model.contacts import Contact, ContactSet
from hwbc_cli.model.robot import Robot, frame_support
from hwbc_cli.model.state import StateMap

Vec3 = tuple[float, float, float]
PAD_RADIUS = 0.015  # m: the pad on the hand (small: the contact point moves ~r·angle as the hand tilts)
SUPPORT_BIT = 4  # collision bit of pad and support (the robots use 1 for feet/floor, 2 for the rest)
SUPPORT_FRICTION = (1.0, 0.005, 0.0001)  # the floor's (DESIGN.md §9): the QP's mu (0.4) is the bound
# QP weights of a point contact: forces like a sole's (Table II), m_x, m_y pinned by the zero
# rectangle anyway, m_z (no row holds it) as heavy as a weight may be, so the QP leaves it at ~0
POINT_Q_DIAG = (1e-3, 1e-3, 1e-3, 1.0, 1.0, 1e6)
DEFAULT_RAMP = 0.5  # s: a scheduled contact's load ramp (experiment/transitions.py)


@dataclass(frozen=True)
class SupportBox:
    size: Vec3  # full edge lengths x, y, z [m], world axes
    offset: Vec3  # centre of the top face minus the contact point at the standing pose, world axes [m]


@dataclass(frozen=True)
class SupportContact:
    role: str  # an interaction role of the robot (robot.yaml frames): its contact's name too
    point: Vec3  # the contact point minus the role frame's origin at the standing pose, world axes [m]
    mu: float  # friction coefficient (eq. 14)
    f_min: float  # minimum normal force [N] (eq. 13)
    f_des: float  # normal force of F_bal^d [N]: the soles share the rest of the weight
    support: SupportBox
    Q_diag: tuple[float, ...] = POINT_Q_DIAG
    # The schedule (experiment/transitions.py; None: engaged from the start, never released, as before
    # schedules existed). Times in s after t = 0; the load is ramped over `ramp` after `engage` and
    # after `release` (the hand leaves the contact set at release + ramp).
    engage: float | None = None
    release: float | None = None
    ramp: float | None = None  # None: DEFAULT_RAMP
    f_max: float | None = None  # maximum normal force [N] (None: no cap); the ramps scale it
    lift: float | None = None  # after release: the hand's reference rises this much [m] over `ramp`

    @property
    def frame(self) -> str:
        """The name of the contact frame (pinocchio frame and MuJoCo site) that with_supports adds."""
        return f"{self.role}_contact"

    @property
    def scheduled(self) -> bool:
        """Engaged or released during the run (else a balancing contact throughout)."""
        return self.engage is not None or self.release is not None

    @property
    def ramp_s(self) -> float:
        return DEFAULT_RAMP if self.ramp is None else self.ramp

    def engaged(self, t: float) -> bool:
        """A balancing contact at time t: from `engage` (or always) until release + ramp (or always)."""
        after = self.engage is None or t >= self.engage
        return after and (self.release is None or t < self.release + self.ramp_s)

    def load_scale(self, t: float) -> float:
        """s(t) in [0, 1], the factor on f_min, f_des and f_max: 0 at `engage`, rising linearly to 1
        over `ramp`, falling linearly from 1 at `release` to 0 at release + ramp; 1 without a schedule."""
        s = 1.0
        if self.engage is not None:
            s = min(s, (t - self.engage) / self.ramp_s)
        if self.release is not None:
            s = min(s, (self.release + self.ramp_s - t) / self.ramp_s)
        return min(1.0, max(0.0, s))

    def to_dict(self) -> dict[str, object]:
        schedule = {k: getattr(self, k) for k in ("engage", "release", "ramp", "f_max", "lift")}
        return {
            "point": list(self.point), "mu": self.mu, "f_min": self.f_min,
            "f_des": self.f_des, "Q_diag": list(self.Q_diag),
            "support": {"size": list(self.support.size), "offset": list(self.support.offset)},
            # only the keys given: the resolved scenarios (and hashes) from before schedules stay
            **{k: v for k, v in schedule.items() if v is not None},
        }  # fmt: skip


def with_supports(robot: Robot, supports: tuple[SupportContact, ...]) -> Robot:
    """The robot with each support contact added (module docstring); the robot itself if none."""
    if not supports:
        return robot
    model = pin.Model(robot.model)
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.q_stand)
    m0 = robot.mj_model
    scene = mujoco.MjSpec.from_file(str(robot.spec.scene_file))
    add_to_scene(scene, robot, supports)  # checks that each role is an interaction role
    contacts = list(robot.contacts)
    for s in supports:
        fid = robot.frame_ids[s.role]
        p_w = data.oMf[fid].translation + np.asarray(s.point, dtype=float)  # the contact point, standing
        parent = model.frames[fid]
        placement = data.oMi[parent.parentJoint].actInv(pin.SE3(np.eye(3), p_w))
        model.addFrame(pin.Frame(s.frame, parent.parentJoint, fid, placement, pin.FrameType.OP_FRAME))
        contacts.append(
            Contact(
                s.role,
                s.frame,
                (0.0, 0.0),
                (0.0, 0.0),
                s.mu,
                s.f_min,
                floor=False,
                f_des=s.f_des,
                Q_diag=s.Q_diag,
                f_max=math.inf if s.f_max is None else s.f_max,
            )  # fmt: skip
        )
    try:
        mj_model = scene.compile()
    except ValueError as exc:
        raise ModelError(
            f"{robot.spec.scene_file.name}: the support contacts do not compile: {exc}"
        ) from None
    mj_data = mujoco.MjData(mj_model)
    mujoco.mj_forward(mj_model, mj_data)
    if abs(float(mj_model.body_subtreemass[0]) - float(m0.body_subtreemass[0])) > 1e-9:
        raise ModelError("the support contacts' pad changed the robot's mass in MuJoCo")
    roles = {s.role for s in supports}
    hands = tuple(h for h in robot.hands if h not in roles)
    cset = ContactSet(tuple(contacts))
    weight = robot.mass * float(np.linalg.norm(model.gravity.linear))
    if sum(c.f_min for c in cset) >= weight:
        raise ModelError(f"the contacts' f_min add up to more than the robot's weight {weight:.1f} N")
    frame_names = {c.name: c.frame for c in cset} | {h: robot.spec.frames[h] for h in hands}
    frame_ids = {k: model.getFrameId(site) for k, site in frame_names.items()}
    site_ids = {
        k: mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_SITE, site) for k, site in frame_names.items()
    }
    return replace(
        robot, model=model, mj_model=mj_model, state_map=StateMap.build(model, mj_model), contacts=cset,
        hands=hands, frame_ids=frame_ids, frame_support=frame_support(model, list(frame_ids.values())),
        site_ids=site_ids,
    )  # fmt: skip


def add_to_scene(scene: mujoco.MjSpec, robot: Robot, supports: tuple[SupportContact, ...]) -> None:
    """Per support contact, the contact site and the pad on the hand and the box in the world, added to
    `scene` (a MjSpec of robot's scene file; robot: without supports). with_supports compiles the
    plant from it; a renderer (render/video.py) adds them to its own copy of the scene, so a video
    shows the support the run leaned on."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_stand)
    m0 = robot.mj_model
    d0 = mujoco.MjData(m0)
    d0.qpos[:], _ = robot.standing_mj_state()
    mujoco.mj_forward(m0, d0)
    for s in supports:
        if s.role not in robot.hands:
            raise ModelError(
                f"contacts.{s.role}: not an interaction role of robot {robot.name} ({robot.hands})"
            )
        fid, site = robot.frame_ids[s.role], robot.site_ids[s.role]
        p_w = data.oMf[fid].translation + np.asarray(s.point, dtype=float)  # the contact point, standing
        body = int(m0.site_bodyid[site])
        R_b, x_b = d0.xmat[body].reshape(3, 3), d0.xpos[body]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R_b.T.flatten())  # the site's axes: W's, at the standing pose
        hand = scene.body(mujoco.mj_id2name(m0, mujoco.mjtObj.mjOBJ_BODY, body))
        hand.add_site(name=s.frame, pos=R_b.T @ (p_w - x_b), quat=quat, size=[0.01, 0.01, 0.01])
        hand.add_geom(
            name=f"{s.frame}_pad", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[PAD_RADIUS, 0, 0],
            pos=R_b.T @ (p_w + [0.0, 0.0, PAD_RADIUS] - x_b), contype=SUPPORT_BIT, conaffinity=0,
            rgba=[0.9, 0.5, 0.1, 1.0],
        )  # fmt: skip
        half = np.asarray(s.support.size, dtype=float) / 2.0
        scene.worldbody.add_geom(
            name=f"{s.role}_support", type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
            pos=p_w + np.asarray(s.support.offset, dtype=float) - [0.0, 0.0, half[2]],
            contype=0, conaffinity=SUPPORT_BIT, friction=SUPPORT_FRICTION, rgba=[0.6, 0.45, 0.3, 1.0],
        )  # fmt: skip


def releasing(robot: Robot, roles: tuple[str, ...]) -> Robot:
    """The supported robot (with_supports) with the support contacts `roles` off their supports: out
    of the contact set, back among the interaction roles (in robot.yaml's order), the structure of
    Table I for a hand that reaches for or leaves its support (experiment/transitions.py). The
    interaction frame of such a role is its contact frame (the pad's lowest point, world axes at the
    standing pose), not the role's own frame: on and off the support the controller then holds the
    same point, the J_bal rows of the contact and the J_int rows of the hand are the same rows, and
    the logged pose (`<role>_x` ...) is one point throughout. Model and scene stay those of `robot`."""
    if not roles:
        return robot
    frame_of = {c.name: c.frame for c in robot.contacts}
    if missing := [r for r in roles if r not in frame_of or r in robot.spec.contacts.names]:
        raise ModelError(f"{missing}: not support contacts of this robot ({robot.contacts.names})")
    contacts = ContactSet(tuple(c for c in robot.contacts if c.name not in roles))
    hands = tuple(h for h in robot.spec.frames if h in robot.hands or h in roles)
    frame_names = {c.name: c.frame for c in contacts} | {
        h: frame_of[h] if h in roles else robot.spec.frames[h] for h in hands
    }
    model, mj_model = robot.model, robot.mj_model
    frame_ids = {k: model.getFrameId(f) for k, f in frame_names.items()}
    site_ids = {k: mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_SITE, f) for k, f in frame_names.items()}
    return replace(
        robot, contacts=contacts, hands=hands, frame_ids=frame_ids, site_ids=site_ids,
        frame_support=frame_support(model, list(frame_ids.values())),
    )  # fmt: skip
