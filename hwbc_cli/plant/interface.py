"""The plant's side of the controller's interfaces: model error, the torque interface, sensing
(plant/params.py). Each is a no-op when its parameters are off."""

from __future__ import annotations

from collections import deque

import mujoco
import numpy as np

from hwbc_cli.errors import SimulationError
from hwbc_cli.model.state import StateMap
from hwbc_cli.plant.params import ModelMismatch, Sensing, TorqueInterface


def apply_model_error(model: mujoco.MjModel, err: ModelMismatch) -> None:
    """Perturb the plant model's inertial parameters in place (bodies 1…: the robot, not the world)."""
    for name, factor in err.bodies.items():
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 1:
            raise SimulationError(f"plant.model_error.bodies: no body '{name}' in the plant")
        model.body_mass[b] *= factor
        model.body_inertia[b] *= factor
    if not (err.mass or err.com or err.inertia):
        return
    rng = np.random.default_rng(err.seed)
    nb = model.nbody - 1
    m, c, i = rng.standard_normal(nb), rng.standard_normal((nb, 3)), rng.standard_normal((nb, 3))
    model.body_mass[1:] *= np.maximum(0.1, 1.0 + err.mass * m)
    model.body_ipos[1:] += err.com * c
    model.body_inertia[1:] *= np.maximum(0.1, 1.0 + err.inertia * i)


class TorqueChannel:
    """Commanded → applied torque: delay, first-order lag (exact discretisation), noise."""

    def __init__(self, p: TorqueInterface, n: int, dt: float) -> None:
        self.p = p
        self.active = p.active  # params are frozen: asked once, not per tick (dataclasses.fields is slow)
        self._queue: deque[np.ndarray] = deque([np.zeros(n)] * p.delay)
        self._alpha = 1.0 if p.lag == 0.0 else 1.0 - float(np.exp(-dt / p.lag))
        self._applied = np.zeros(n)
        self._rng = np.random.default_rng(p.seed)

    def __call__(self, tau: np.ndarray) -> np.ndarray:
        if not self.active:
            return tau
        if self.p.delay:
            self._queue.append(tau.copy())
            tau = self._queue.popleft()
        self._applied += self._alpha * (tau - self._applied)
        out = self._applied
        return out + self.p.noise * self._rng.standard_normal(len(out)) if self.p.noise else out.copy()


class Sensor:
    """The state the controller sees: (qpos, qvel) with noise, quantization and delay (MuJoCo layout)."""

    def __init__(self, p: Sensing, state_map: StateMap) -> None:
        self.p, self.sm = p, state_map
        self.active = p.active
        self._rng = np.random.default_rng(p.seed)
        self._queue: deque[tuple[np.ndarray, np.ndarray]] = deque()

    def __call__(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not self.active:
            return qpos, qvel
        qpos, qvel = qpos.copy(), qvel.copy()
        p, sm, rng = self.p, self.sm, self._rng
        q, v = qpos[sm.qpos_idx], qvel[sm.dof_idx]
        if p.q_noise:
            q = q + p.q_noise * rng.standard_normal(len(q))
        if p.q_quantum:
            q = np.round(q / p.q_quantum) * p.q_quantum
        if p.v_noise:
            v = v + p.v_noise * rng.standard_normal(len(v))
        if p.v_quantum:
            v = np.round(v / p.v_quantum) * p.v_quantum
        qpos[sm.qpos_idx], qvel[sm.dof_idx] = q, v
        if p.base_noise:
            a = sm.free_qpos + 3
            dq = np.empty(4)
            mujoco.mju_axisAngle2Quat(dq, *_axis_angle(p.base_noise * rng.standard_normal(3)))
            out = np.empty(4)
            mujoco.mju_mulQuat(out, qpos[a : a + 4], dq)  # a rotation in the base frame
            qpos[a : a + 4] = out
        if not p.delay:
            return qpos, qvel
        self._queue.append((qpos, qvel))
        if len(self._queue) <= p.delay:  # until the pipeline is full: the oldest state seen
            return self._queue[0]
        return self._queue.popleft()


def _axis_angle(r: np.ndarray) -> tuple[np.ndarray, float]:
    angle = float(np.linalg.norm(r))
    return (r / angle if angle > 0 else np.array([1.0, 0.0, 0.0])), angle
