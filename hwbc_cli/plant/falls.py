"""When a run counts as fallen (DESIGN.md §9): checked by the plant after every control period."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
def _standing(
    subtree_com, qpos, site_xpos, sites, a, com_z0, com_drop, cos_tilt_max, contact_lift
):  # pragma: no cover
    """True if none of FallCheck.reason's checks fires, by the same float arithmetic in one compiled
    call (the Python checks, which say why, run only when this is False)."""
    drop = com_z0 - subtree_com[0, 2]
    if not (drop <= com_drop and math.isfinite(drop)):
        return False
    w, x, y, z = qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]
    cos_tilt = 1.0 - 2.0 * (x * x + y * y) / (w * w + x * x + y * y + z * z)
    if not cos_tilt >= cos_tilt_max:
        return False
    for i in range(sites.shape[0]):
        if not site_xpos[sites[i], 2] <= contact_lift:
            return False
    return True


@dataclass(frozen=True)
class FallLimits:
    com_drop: float = 0.15  # m below the CoM height at the start
    base_tilt: float = 0.6  # rad between the base z axis and W's z axis
    contact_lift: float = 0.02  # m of a contact frame's origin above the floor (z = 0)


class FallCheck:
    """FallLimits applied to one MuJoCo model: `reason(data)` is why the robot counts as fallen, or None.

    contacts: (name, MuJoCo site id) of the contact frames that must stay on the floor."""

    def __init__(self, limits: FallLimits, free_qpos: int, contacts: list[tuple[str, int]]) -> None:
        self.limits = limits
        self._free_qpos = free_qpos
        self._contacts = contacts
        self._cos_tilt_max = math.cos(limits.base_tilt)
        self.com_z0 = 0.0
        self._views: tuple[Any, ...] | None = None  # (data, its subtree_com, qpos, site_xpos)
        self._sites = np.array([site for _, site in contacts], dtype=np.int64)

    def start(self, data: mujoco.MjData) -> None:
        """The CoM height that com_drop is measured from."""
        self.com_z0 = float(data.subtree_com[0][2])

    def reason(self, d: mujoco.MjData) -> str | None:
        """Called every tick: plain float arithmetic on views of d's arrays (made once per MjData:
        each attribute access of the bindings makes a new numpy view)."""
        views = self._views
        if views is None or views[0] is not d:
            views = self._views = (d, d.subtree_com, d.qpos, d.site_xpos)
        _, subtree_com, qpos, site_xpos = views
        lim = self.limits
        if _standing(subtree_com, qpos, site_xpos, self._sites, self._free_qpos, self.com_z0, lim.com_drop,
                     self._cos_tilt_max, lim.contact_lift):  # fmt: skip
            return None
        drop = self.com_z0 - float(subtree_com[0, 2])
        if drop > self.limits.com_drop:
            return f"CoM dropped {drop:.3f} m"
        a = self._free_qpos
        w, x, y, z = qpos[a + 3 : a + 7].tolist()
        cos_tilt = 1.0 - 2.0 * (x * x + y * y) / (w * w + x * x + y * y + z * z)  # R[2, 2] of the base
        if not math.isfinite(cos_tilt) or cos_tilt < self._cos_tilt_max:
            if not np.all(np.isfinite(d.qpos)):
                return "simulation diverged (non-finite state)"
            return f"base tilted {math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt)))):.1f} deg"
        for name, site in self._contacts:
            z_site = float(site_xpos[site, 2])
            if z_site > self.limits.contact_lift:
                return f"contact {name} lifted {z_site:.3f} m"
        if not math.isfinite(drop):
            return "simulation diverged (non-finite state)"
        return None
