"""The fall check (plant/falls.py): its compiled pre-check never hides a fall the Python checks see.

FallCheck.reason returns None at once when the compiled `_standing` says every limit holds; only
otherwise do the Python checks run (and say why). Over states on both sides of each limit, and with
NaN and inf in the state, the answer must equal that of the Python checks alone.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from hwbc_cli.plant import falls
from hwbc_cli.plant.plant import Plant


def _states(robot, plant):
    """(label, qpos) with the CoM lowered, the base tilted, a sole raised, around each limit."""
    q0, _ = robot.standing_mj_state()
    a = robot.state_map.free_qpos
    lim = plant.falls.limits
    out = [("standing", q0.copy())]
    for dz in (lim.com_drop - 0.01, lim.com_drop + 0.01, 0.5):  # the whole robot lowered
        q = q0.copy()
        q[a + 2] -= dz
        out.append((f"lowered {dz:.2f}", q))
    for tilt in (lim.base_tilt - 0.02, lim.base_tilt + 0.02, math.pi / 2):  # rotated about x
        q = q0.copy()
        q[a + 3 : a + 7] = (math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0)
        out.append((f"tilted {tilt:.2f}", q))
    for dz in (lim.contact_lift - 0.005, lim.contact_lift + 0.005):  # the whole robot raised
        q = q0.copy()
        q[a + 2] += dz
        out.append((f"raised {dz:.3f}", q))
    for bad in (np.nan, np.inf, -np.inf):
        for k in (a + 2, a + 4, a + 10):
            q = q0.copy()
            q[k] = bad
            out.append((f"{bad} at {k}", q))
    return out


def test_the_compiled_precheck_gives_the_python_checks_answer(robot, monkeypatch):
    plant = Plant(robot)
    q0, v0 = robot.standing_mj_state()
    plant.reset(q0, v0)
    seen = set()
    for label, qpos in _states(robot, plant):
        plant.data.qpos[:] = qpos
        with np.errstate(all="ignore"):
            mujoco.mj_kinematics(plant.model, plant.data)
            mujoco.mj_comPos(plant.model, plant.data)
            fast = plant.fall_reason()
            with monkeypatch.context() as m:
                m.setattr(falls, "_standing", lambda *a: False)  # the Python checks alone
                slow = plant.fall_reason()
        assert fast == slow, label
        seen.add((fast or "none").split()[0])
    assert {"none", "CoM", "base", "contact", "simulation"} <= seen, seen
