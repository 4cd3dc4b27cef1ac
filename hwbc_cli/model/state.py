"""MuJoCo qpos/qvel ↔ pinocchio q/v (DESIGN.md §4).

MuJoCo's free joint: qpos = (p, quat_wxyz), qvel = (ṗ in W, ω in the body frame).
Pinocchio's free flyer: q = (p, quat_xyzw), v = (Rᵀṗ, ω) — both in the body frame.
So v = S(q) qvel with S = blkdiag(Rᵀ, I₃, I_n); joint entries are matched by name,
and joints locked on the controller side (the neck) are simply left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin
from numba import njit

from hwbc_cli.errors import ModelError

# The quaternion orders, named once: pinocchio's (x, y, z, w) = MuJoCo's (w, x, y, z)[WXYZ_TO_XYZW].
# quat_wxyz_to_xyzw / quat_xyzw_to_wxyz apply it to a quaternion; StateMap.to_pin folds the same
# permutation into its one gather of qpos (StateMap.__post_init__).
WXYZ_TO_XYZW = (1, 2, 3, 0)
XYZW_TO_WXYZ = (3, 0, 1, 2)


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def _to_pin(qpos, qvel, q_take, v_take, a, d):  # pragma: no cover (compiled)
    """StateMap.to_pin in one compiled call (called every tick, where numpy's per-call cost on
    4- and 3-vectors was most of the time): the gathers, the quaternion normalized, and
    v_lin = Rᵀ ṗ with R as mju_quat2Mat forms it from MuJoCo's (unnormalized) quaternion."""
    q = np.empty(q_take.shape[0])
    for i in range(q_take.shape[0]):
        q[i] = qpos[q_take[i]]
    s = math.sqrt(q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6])
    for i in range(3, 7):
        q[i] /= s
    v = np.empty(v_take.shape[0])
    for i in range(v_take.shape[0]):
        v[i] = qvel[v_take[i]]
    w, x, y, z = qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]
    R = np.empty((3, 3))
    if w == 1.0 and x == 0.0 and y == 0.0 and z == 0.0:  # mju_quat2Mat's shortcut
        R[:] = 0.0
        R[0, 0] = R[1, 1] = R[2, 2] = 1.0
    else:
        q00, q01, q02, q03 = w * w, w * x, w * y, w * z
        q11, q12, q13, q22, q23, q33 = x * x, x * y, x * z, y * y, y * z, z * z
        R[0, 0], R[1, 1], R[2, 2] = q00 + q11 - q22 - q33, q00 - q11 + q22 - q33, q00 - q11 - q22 + q33
        R[0, 1], R[0, 2] = 2.0 * (q12 - q03), 2.0 * (q13 + q02)
        R[1, 0], R[1, 2] = 2.0 * (q12 + q03), 2.0 * (q23 - q01)
        R[2, 0], R[2, 1] = 2.0 * (q13 - q02), 2.0 * (q23 + q01)
    for i in range(3):
        v[i] = R[0, i] * qvel[d] + R[1, i] * qvel[d + 1] + R[2, i] * qvel[d + 2]
    return q, v


def quat_wxyz_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo (w,x,y,z) → pinocchio (x,y,z,w)."""
    return np.asarray(quat_wxyz)[..., list(WXYZ_TO_XYZW)]


def quat_xyzw_to_wxyz(quat_xyzw: np.ndarray) -> np.ndarray:
    """Inverse of quat_wxyz_to_xyzw."""
    return np.asarray(quat_xyzw)[..., list(XYZW_TO_WXYZ)]


@dataclass(frozen=True)
class StateMap:
    """Index maps between a MuJoCo model with a free joint and a pinocchio free-flyer model.

    qpos_idx[k] / dof_idx[k]: MuJoCo qpos / qvel address of pinocchio's k-th actuated joint
    (pinocchio order, hinges only). act_idx[k]: MuJoCo actuator driving that joint.
    """

    free_qpos: int
    free_dof: int
    qpos_idx: np.ndarray
    dof_idx: np.ndarray
    act_idx: np.ndarray
    joint_names: tuple[str, ...]
    _q_take: np.ndarray = field(init=False, repr=False, compare=False)
    _v_take: np.ndarray = field(init=False, repr=False, compare=False)

    @classmethod
    def build(cls, pin_model: pin.Model, mj_model: mujoco.MjModel) -> StateMap:
        free = [j for j in range(mj_model.njnt) if mj_model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if len(free) != 1:
            raise ModelError(f"the MuJoCo model needs exactly one free joint, found {len(free)}")
        names = tuple(pin_model.names[j] for j in range(2, pin_model.njoints))
        qpos_idx, dof_idx, act_idx = [], [], []
        for name in names:
            jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ModelError(f"joint '{name}' of the pinocchio model is missing in the MuJoCo model")
            if pin_model.joints[pin_model.getJointId(name)].nq != 1:
                raise ModelError(f"joint '{name}': only 1-dof joints are supported besides the base")
            qpos_idx.append(mj_model.jnt_qposadr[jid])
            dof_idx.append(mj_model.jnt_dofadr[jid])
            acts = [a for a in range(mj_model.nu) if mj_model.actuator_trnid[a, 0] == jid]
            if len(acts) != 1:
                raise ModelError(f"joint '{name}' needs exactly one actuator in the scene, found {len(acts)}")
            act_idx.append(acts[0])
        return cls(
            free_qpos=int(mj_model.jnt_qposadr[free[0]]),
            free_dof=int(mj_model.jnt_dofadr[free[0]]),
            qpos_idx=np.array(qpos_idx, dtype=int),
            dof_idx=np.array(dof_idx, dtype=int),
            act_idx=np.array(act_idx, dtype=int),
            joint_names=names,
        )

    def __post_init__(self) -> None:
        a = self.free_qpos
        quat = [a + 3 + k for k in WXYZ_TO_XYZW]  # MuJoCo's quaternion addresses in pinocchio's order
        take_q = np.concatenate([np.arange(a, a + 3), quat, self.qpos_idx])
        object.__setattr__(self, "_q_take", take_q.astype(int))
        object.__setattr__(self, "_v_take", self.mj_dofs)

    @property
    def mj_dofs(self) -> np.ndarray:
        """MuJoCo qvel addresses of pinocchio's v, in pinocchio's order (base first)."""
        return np.concatenate([np.arange(self.free_dof, self.free_dof + 6), self.dof_idx])

    def base_rotation(self, qpos: np.ndarray) -> np.ndarray:
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, qpos[self.free_qpos + 3 : self.free_qpos + 7])
        return R.reshape(3, 3)

    def velocity_map(self, qpos: np.ndarray) -> np.ndarray:
        """S with v = S qvel[mj_dofs]: blkdiag(Rᵀ, I₃, I_n)."""
        n = len(self.dof_idx)
        S = np.eye(6 + n)
        S[:3, :3] = self.base_rotation(qpos).T
        return S

    def to_pin(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo (qpos, qvel) → pinocchio (q, v) (new arrays)."""
        # (p, quat xyzw, joints) in one gather, the quaternion normalized; v_lin = Rᵀ ṗ
        return _to_pin(qpos, qvel, self._q_take, self._v_take, self.free_qpos, self.free_dof)

    def to_mj(self, q: np.ndarray, v: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Write pinocchio (q, v) into MuJoCo qpos/qvel in place (locked joints untouched)."""
        a, d = self.free_qpos, self.free_dof
        qpos[a : a + 3] = q[:3]
        qpos[a + 3 : a + 7] = quat_xyzw_to_wxyz(q[3:7])
        qpos[self.qpos_idx] = q[7:]
        R = self.base_rotation(qpos)
        qvel[d : d + 3] = R @ v[:3]
        qvel[d + 3 : d + 6] = v[3:6]
        qvel[self.dof_idx] = v[6:]
