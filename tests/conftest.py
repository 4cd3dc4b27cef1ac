"""Shared fixtures and the tolerances the tests use (named once)."""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
import pytest  # noqa: E402

from hwbc_cli.model.robot import Robot, load_robot  # noqa: E402

# Two engines computing the same rigid-body quantities: agreement is limited by round-off only.
ROUNDOFF_REL = 1e-9
# Identities of the CoM-coordinate dynamics (§5) and the projectors (§7), relative to the norms involved.
IDENTITY_REL = 1e-9
N_RANDOM_STATES = 12


@pytest.fixture(scope="session")
def robot() -> Robot:
    return load_robot("toro")


def random_state(robot: Robot, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A seeded random MuJoCo (qpos, qvel): base pose and twist, joints within ±0.8 rad of standing.

    Locked (neck) joints stay at their locked value, which is what the pinocchio model assumes.
    """
    rng = np.random.default_rng(seed)
    qpos, _ = robot.standing_mj_state()
    qvel = np.zeros(robot.mj_model.nv)
    sm = robot.state_map
    qpos[sm.free_qpos : sm.free_qpos + 3] = rng.uniform(-0.5, 0.5, 3) + [0, 0, 0.9]
    quat = rng.normal(size=4)
    qpos[sm.free_qpos + 3 : sm.free_qpos + 7] = quat / np.linalg.norm(quat)
    qpos[sm.qpos_idx] += rng.uniform(-0.8, 0.8, len(sm.qpos_idx))
    qvel[sm.free_dof : sm.free_dof + 6] = rng.normal(size=6)
    qvel[sm.dof_idx] = rng.normal(size=len(sm.dof_idx))
    return qpos, qvel


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-12))


@pytest.fixture(scope="module")  # module: follows a module's own `robot` (test_state.py: every robot)
def mj_data(robot: Robot) -> mujoco.MjData:
    return mujoco.MjData(robot.mj_model)


@pytest.fixture(scope="module")
def pin_data(robot: Robot) -> pin.Data:
    return robot.model.createData()


def yaml_paths(node, prefix=()):
    """Every key path of a nested YAML document (dicts and lists), the document itself first."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from yaml_paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from yaml_paths(v, (*prefix, i))
