#!/usr/bin/env python3
"""Generate toro.xml (robot file, read by MuJoCo and pinocchio) and scene.xml (MuJoCo only).

Standalone: stdlib + numpy + pyyaml.  Torque limits and locked joints come from robot.yaml,
so the scene's motors cannot drift from it.  Deterministic: rerunning reproduces the files
byte for byte.

    python robots/toro/generate.py            # writes next to this script
    python robots/toro/generate.py --out DIR  # writes into DIR (robot.yaml still read from here)

Conventions: pelvis frame x forward, y left, z up; zero pose = straight legs, arms hanging;
every link's inertia is that of a solid primitive (box / cylinder along z / sphere) of the
link's mass, located where the link's (collision-free) geom is.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent

# ---------------------------------------------------------------- dimensions [m]
HIP_Y_OFFSET = 0.09  # lateral hip spacing (each side)
HIP_Z_DROP = 0.02  # pelvis origin -> hip_z joint
HIP_X_DROP = 0.03  # hip_z joint -> hip_x/hip_y joints (all three axes intersect there)
THIGH = 0.41  # hip -> knee
SHANK = 0.41  # knee -> ankle
ANKLE_HEIGHT = 0.09  # ankle axes -> sole
FOOT_X = (-0.07, 0.13)  # foot box in the sole frame
FOOT_Y = (-0.045, 0.045)
FOOT_THICK = 0.04
PELVIS_Z = ANKLE_HEIGHT + SHANK + THIGH + HIP_X_DROP + HIP_Z_DROP  # soles at z = 0 in zero pose
WAIST_UP = 0.10  # pelvis -> waist_z joint (torso origin)
SHOULDER_UP = 0.36  # torso origin -> shoulder centre height
SHOULDER_Y0 = 0.17  # torso -> shoulder_y joint (lateral)
SHOULDER_Y1 = 0.05  # shoulder_y -> shoulder_x joint (lateral); shoulder centre at 0.22
SHOULDER_Z_DROP = 0.03  # shoulder centre -> shoulder_z body origin
UPPER_ARM = 0.31  # shoulder centre -> elbow
FOREARM = 0.26  # elbow -> wrist_z
WRIST_GAP = 0.02  # wrist_z -> wrist_x
TCP = 0.08  # wrist_x -> hand (TCP) site
NECK_UP = 0.44  # torso origin -> neck_z
HEAD_UP = 0.06  # neck_z -> neck_y (head origin)
HEAD_R = 0.10
HEAD_CENTRE = 0.08  # head origin -> sphere centre; top of head = PELVIS_Z + ... = 1.74

# ---------------------------------------------------------------- masses [kg] (total 76.4)
MASS = {
    "pelvis": 11.4,
    "torso": 21.0,
    "neck": 0.8,
    "head": 4.2,
    # per leg: 13.5
    "hip_z": 1.5,
    "hip_x": 2.0,
    "thigh": 5.0,
    "shank": 3.2,
    "ankle": 0.8,
    "foot": 1.0,
    # per arm: 6.0
    "shoulder_y": 1.2,
    "shoulder_x": 1.0,
    "upper_arm": 1.5,
    "forearm": 1.2,
    "wrist": 0.5,
    "hand": 0.6,
}

# armature: reflected rotor inertia [kg m^2] (estimates)
ARMATURE = {
    "hip_z": 0.10,
    "hip_x": 0.20,
    "hip_y": 0.20,
    "knee_y": 0.20,
    "ankle_y": 0.15,
    "ankle_x": 0.05,
    "waist_z": 0.15,
    "shoulder_y": 0.10,
    "shoulder_x": 0.10,
    "shoulder_z": 0.05,
    "elbow_y": 0.05,
    "wrist_z": 0.01,
    "wrist_x": 0.01,
    "neck_z": 0.01,
    "neck_y": 0.01,
}

# joint ranges [rad]; for x/z joints of the right side the range is mirrored (lo, hi) -> (-hi, -lo)
RANGE = {
    "hip_z": (-0.4, 0.8),
    "hip_x": (-0.4, 0.8),
    "hip_y": (-2.0, 0.6),
    "knee_y": (-0.1, 2.4),
    "ankle_y": (-1.0, 0.8),
    "ankle_x": (-0.5, 0.5),
    "waist_z": (-1.0, 1.0),
    "shoulder_y": (-3.0, 1.0),
    "shoulder_x": (-0.3, 2.0),
    "shoulder_z": (-2.0, 2.0),
    "elbow_y": (-2.4, 0.1),
    "wrist_z": (-2.5, 2.5),
    "wrist_x": (-1.5, 1.5),
    "neck_z": (-1.0, 1.0),
    "neck_y": (-0.5, 0.8),
}
AXIS = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}

FOOT_CONTACT = 'contype="1" conaffinity="1" condim="3" friction="1 0.005 0.0001"'
NO_CONTACT = 'contype="2" conaffinity="0"'


def fmt(*xs: float) -> str:
    out = []
    for x in xs:
        s = f"{float(x):.12g}"
        out.append("0" if s == "-0" else s)
    return " ".join(out)


def inertia(shape: str, mass: float, size: tuple[float, ...]) -> tuple[float, float, float]:
    """Diagonal inertia about the centre of a solid primitive (MuJoCo size convention: half sizes)."""
    if shape == "box":
        a, b, c = (2 * s for s in size)
        return (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)
    if shape == "cylinder":  # axis z, size = (radius, half height)
        r, hh = size
        h = 2 * hh
        ixx = mass * (3 * r * r + h * h) / 12
        return (ixx, ixx, mass * r * r / 2)
    if shape == "sphere":
        i = 0.4 * mass * size[0] ** 2
        return (i, i, i)
    raise ValueError(shape)


class Body:
    def __init__(self, name, pos, joint=None, link=None, shape="box", size=(), cpos=(0, 0, 0), foot=False):
        self.name, self.pos, self.joint = name, pos, joint
        self.mass = MASS[link]
        self.shape, self.size, self.cpos, self.foot = shape, size, cpos, foot
        self.sites: list[tuple[str, tuple[float, float, float]]] = []
        self.children: list[Body] = []

    def add(self, child: Body) -> Body:
        self.children.append(child)
        return child

    def lines(self, depth: int, root: bool = False) -> list[str]:
        ind = "  " * depth
        out = [f'{ind}<body name="{self.name}" pos="{fmt(*self.pos)}">']
        if root:
            out.append(f'{ind}  <freejoint name="root"/>')
        if self.joint is not None:
            jname, kind, ax = self.joint
            lo, hi = RANGE[kind]
            if jname.startswith("r_") and ax in "xz":
                lo, hi = -hi, -lo
            out.append(
                f'{ind}  <joint name="{jname}" type="hinge" axis="{fmt(*AXIS[ax])}" '
                f'range="{fmt(lo, hi)}" armature="{fmt(ARMATURE[kind])}"/>'
            )
        diag = inertia(self.shape, self.mass, self.size)
        out.append(
            f'{ind}  <inertial pos="{fmt(*self.cpos)}" mass="{fmt(self.mass)}" diaginertia="{fmt(*diag)}"/>'
        )
        col = FOOT_CONTACT if self.foot else NO_CONTACT
        out.append(
            f'{ind}  <geom name="{self.name}_geom" type="{self.shape}" size="{fmt(*self.size)}" '
            f'pos="{fmt(*self.cpos)}" {col}/>'
        )
        for sname, spos in self.sites:
            out.append(f'{ind}  <site name="{sname}" pos="{fmt(*spos)}" size="0.01"/>')
        for c in self.children:
            out.extend(c.lines(depth + 1))
        out.append(f"{ind}</body>")
        return out


def build_tree() -> Body:
    pelvis = Body("pelvis", (0, 0, PELVIS_Z), link="pelvis", size=(0.10, 0.14, 0.07))
    for s, sy in (("r", -1.0), ("l", 1.0)):
        hz = pelvis.add(
            Body(
                f"hip_z_link_{s}",
                (0, sy * HIP_Y_OFFSET, -HIP_Z_DROP),
                (f"{s}_hip_z", "hip_z", "z"),
                "hip_z",
                size=(0.05, 0.05, 0.03),
                cpos=(0, 0, -0.01),
            )
        )
        hx = hz.add(
            Body(
                f"hip_x_link_{s}",
                (0, 0, -HIP_X_DROP),
                (f"{s}_hip_x", "hip_x", "x"),
                "hip_x",
                size=(0.05, 0.04, 0.05),
            )
        )
        th = hx.add(
            Body(
                f"thigh_{s}",
                (0, 0, 0),
                (f"{s}_hip_y", "hip_y", "y"),
                "thigh",
                "cylinder",
                (0.065, 0.18),
                (0, 0, -0.20),
            )
        )
        sh = th.add(
            Body(
                f"shank_{s}",
                (0, 0, -THIGH),
                (f"{s}_knee_y", "knee_y", "y"),
                "shank",
                "cylinder",
                (0.05, 0.18),
                (0, 0, -0.20),
            )
        )
        an = sh.add(
            Body(
                f"ankle_link_{s}",
                (0, 0, -SHANK),
                (f"{s}_ankle_y", "ankle_y", "y"),
                "ankle",
                size=(0.03, 0.03, 0.03),
            )
        )
        hx_ = (FOOT_X[1] - FOOT_X[0]) / 2
        hy_ = (FOOT_Y[1] - FOOT_Y[0]) / 2
        ft = an.add(
            Body(
                f"foot_{s}",
                (0, 0, 0),
                (f"{s}_ankle_x", "ankle_x", "x"),
                "foot",
                size=(hx_, hy_, FOOT_THICK / 2),
                cpos=(
                    (FOOT_X[0] + FOOT_X[1]) / 2,
                    (FOOT_Y[0] + FOOT_Y[1]) / 2,
                    -ANKLE_HEIGHT + FOOT_THICK / 2,
                ),
                foot=True,
            )
        )
        ft.sites.append((f"sole_{s}", (0, 0, -ANKLE_HEIGHT)))

    torso = pelvis.add(
        Body(
            "torso",
            (0, 0, WAIST_UP),
            ("waist_z", "waist_z", "z"),
            "torso",
            size=(0.12, 0.17, 0.21),
            cpos=(-0.02, 0, 0.22),
        )
    )
    for s, sy in (("r", -1.0), ("l", 1.0)):
        s0 = torso.add(
            Body(
                f"shoulder_y_link_{s}",
                (0, sy * SHOULDER_Y0, SHOULDER_UP),
                (f"{s}_shoulder_y", "shoulder_y", "y"),
                "shoulder_y",
                size=(0.04, 0.03, 0.04),
                cpos=(0, sy * 0.02, 0),
            )
        )
        s1 = s0.add(
            Body(
                f"shoulder_x_link_{s}",
                (0, sy * SHOULDER_Y1, 0),
                (f"{s}_shoulder_x", "shoulder_x", "x"),
                "shoulder_x",
                size=(0.04, 0.04, 0.04),
            )
        )
        ua = s1.add(
            Body(
                f"upper_arm_{s}",
                (0, 0, -SHOULDER_Z_DROP),
                (f"{s}_shoulder_z", "shoulder_z", "z"),
                "upper_arm",
                "cylinder",
                (0.045, 0.12),
                (0, 0, -0.12),
            )
        )
        fa = ua.add(
            Body(
                f"forearm_{s}",
                (0, 0, -(UPPER_ARM - SHOULDER_Z_DROP)),
                (f"{s}_elbow_y", "elbow_y", "y"),
                "forearm",
                "cylinder",
                (0.04, 0.11),
                (0, 0, -0.13),
            )
        )
        wr = fa.add(
            Body(
                f"wrist_link_{s}",
                (0, 0, -FOREARM),
                (f"{s}_wrist_z", "wrist_z", "z"),
                "wrist",
                size=(0.025, 0.025, 0.015),
                cpos=(0, 0, -0.01),
            )
        )
        hd = wr.add(
            Body(
                f"hand_link_{s}",
                (0, 0, -WRIST_GAP),
                (f"{s}_wrist_x", "wrist_x", "x"),
                "hand",
                size=(0.02, 0.04, 0.05),
                cpos=(0, 0, -0.05),
            )
        )
        hd.sites.append((f"hand_{s}", (0, 0, -TCP)))
    nk = torso.add(
        Body(
            "neck_link",
            (0, 0, NECK_UP),
            ("neck_z", "neck_z", "z"),
            "neck",
            "cylinder",
            (0.04, 0.03),
            (0, 0, 0.03),
        )
    )
    nk.add(
        Body(
            "head",
            (0, 0, HEAD_UP),
            ("neck_y", "neck_y", "y"),
            "head",
            "sphere",
            (HEAD_R,),
            (0, 0, HEAD_CENTRE),
        )
    )
    return pelvis


def joint_names(b: Body) -> list[str]:
    out = [b.joint[0]] if b.joint else []
    for c in b.children:
        out += joint_names(c)
    return out


def robot_xml(tree: Body) -> str:
    lines = [
        "<!-- Generated by robots/toro/generate.py; do not edit by hand. -->",
        '<mujoco model="toro">',
        '  <compiler angle="radian"/>',
        "  <worldbody>",
    ]
    lines += tree.lines(2, root=True)
    lines += ["  </worldbody>", "</mujoco>", ""]
    return "\n".join(lines)


def scene_xml(tree: Body, cfg: dict) -> str:
    tau = cfg["torque_limits"]
    locked = cfg["locked_joints"]
    names = joint_names(tree)
    actuated = [j for j in names if j not in locked]
    if set(actuated) != set(tau):
        raise SystemExit(f"robot.yaml torque_limits {sorted(tau)} != actuated joints {sorted(actuated)}")
    lines = [
        "<!-- Generated by robots/toro/generate.py; do not edit by hand. MuJoCo only. -->",
        '<mujoco model="toro_scene">',
        '  <include file="toro.xml"/>',
        '  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>',
        "  <worldbody>",
        '    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>',
        '    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="1"'
        ' friction="1 0.005 0.0001"/>',
        "  </worldbody>",
        "  <actuator>",
    ]
    for j in actuated:
        t = float(tau[j])
        lines.append(
            f'    <motor name="{j}" joint="{j}" gear="1" ctrllimited="true" ctrlrange="{fmt(-t, t)}"/>'
        )
    lines += ["  </actuator>", "  <equality>"]
    for j, v in locked.items():
        lines.append(f'    <joint name="lock_{j}" joint1="{j}" polycoef="{fmt(float(v), 0, 0, 0, 0)}"/>')
    lines += ["  </equality>", "</mujoco>", ""]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE, help="output directory (default: next to this script)")
    args = ap.parse_args()
    cfg = yaml.safe_load((HERE / "robot.yaml").read_text())
    tree = build_tree()
    total = sum(MASS[k] for k in ("pelvis", "torso", "neck", "head")) + 2 * sum(
        MASS[k]
        for k in (
            "hip_z",
            "hip_x",
            "thigh",
            "shank",
            "ankle",
            "foot",
            "shoulder_y",
            "shoulder_x",
            "upper_arm",
            "forearm",
            "wrist",
            "hand",
        )
    )
    assert abs(total - 76.4) < 1e-9, total
    assert np.isclose(PELVIS_Z + WAIST_UP + NECK_UP + HEAD_UP + HEAD_CENTRE + HEAD_R, 1.74)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "toro.xml").write_text(robot_xml(tree))
    (args.out / "scene.xml").write_text(scene_xml(tree, cfg))


if __name__ == "__main__":
    main()
