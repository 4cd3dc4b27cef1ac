#!/usr/bin/env python3
"""Generate talos.xml (robot file, read by MuJoCo and pinocchio) and scene.xml (MuJoCo only) from
PAL Robotics' Talos in example-robot-data (PyPI `example-robot-data` 6.0.0, Apache-2.0).

Standalone: stdlib + numpy + pyyaml; needs example-robot-data only here, never at run time.
Deterministic: rerunning reproduces the files byte for byte.

    python robots/talos/generate.py                  # writes next to this script
    python robots/talos/generate.py --out DIR        # writes into DIR (robot.yaml still read from here)
    python robots/talos/generate.py --data TALOS_DATA  # .../example-robot-data/robots/talos_data

Source: robots/talos_reduced.urdf (kinematics, inertials, joint ranges, efforts) and srdf/talos.srdf
(rotor_params → armature = rotor inertia × gear ratio²). From the URDF's collision meshes only their
bounding boxes are taken, as visual-only boxes (no mesh is written).

What the generator does:
- one MJCF body per link that moves (the root `base_link` with a free joint `root_joint`, and the
  child of each revolute joint); links attached by fixed joints are merged into the moving link
  they hang on (mass, CoM and inertia combined exactly, as pinocchio's URDF parser does), their
  frames kept where robot.yaml needs them as sites (soles, tool flanges);
- inertials of unmerged links are the URDF's numbers unchanged (17 significant digits are written
  wherever a value is computed, so nothing is lost to a 6-digit export);
- joints keep the URDF's names, axes and ranges; armature from the SRDF's rotor_params;
- box feet at the soles = robot.yaml's contact rectangles (the only geoms that collide);
- the scene: floor, options as toro's, one motor per actuated joint (ctrlrange = robot.yaml's
  torque limits, checked against the URDF's efforts) and an equality per locked joint.
The base is placed so that the soles are at z = 0 with every joint at zero.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
DIST = "example-robot-data"
DATA_IN_DIST = "cmeel.prefix/share/example-robot-data/robots/talos_data"
PACKAGE = "package://example-robot-data/robots/talos_data/"
URDF = "robots/talos_reduced.urdf"
SRDF = "srdf/talos.srdf"
ROOT_JOINT = "root_joint"  # pinocchio's name for a URDF free flyer

# frames of the URDF that the robot file keeps as sites (robot.yaml addresses them)
SITES = ("right_sole_link", "left_sole_link", "wrist_right_ft_tool_link", "wrist_left_ft_tool_link")
FEET = {"sole_r": "right_sole_link", "sole_l": "left_sole_link"}  # robot.yaml contact → sole site
FOOT_THICK = 0.04  # foot box height above the sole [m]

FOOT_CONTACT = 'contype="1" conaffinity="1" condim="3" friction="1 0.005 0.0001"'
NO_CONTACT = 'contype="2" conaffinity="0"'


def fmt(*xs: float) -> str:
    """Shortest text that reads back as the same double (URDF values come out as written)."""
    out = []
    for x in xs:
        s = repr(float(x))
        if s.endswith(".0"):
            s = s[:-2]
        out.append("0" if s == "-0" else s)
    return " ".join(out)


def fmt_geom(*xs: float) -> str:
    """Visual geometry: 0.1 mm is plenty."""
    out = []
    for x in xs:
        s = f"{float(x):.4f}".rstrip("0").rstrip(".")
        out.append("0" if s in ("-0", "") else s)
    return " ".join(out)


# ---------------------------------------------------------------- rigid transforms
def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def quat_of_rpy(rpy: np.ndarray) -> np.ndarray:
    """URDF rpy (fixed axes x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll)) as a quaternion (w, x, y, z)."""
    r, p, y = rpy
    qx = np.array([math.cos(r / 2), math.sin(r / 2), 0.0, 0.0])
    qy = np.array([math.cos(p / 2), 0.0, math.sin(p / 2), 0.0])
    qz = np.array([math.cos(y / 2), 0.0, 0.0, math.sin(y / 2)])
    return quat_mul(qz, quat_mul(qy, qx))


def rot(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@dataclass(frozen=True)
class Pose:
    """x_parent = R(quat) x_child + pos."""

    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))

    def identity_rotation(self) -> bool:
        return bool(np.array_equal(self.quat, [1.0, 0.0, 0.0, 0.0]))

    def R(self) -> np.ndarray:
        return np.eye(3) if self.identity_rotation() else rot(self.quat)

    def __mul__(self, other: Pose) -> Pose:
        if self.identity_rotation() and other.identity_rotation():
            return Pose(self.pos + other.pos, self.quat)
        q = quat_mul(self.quat, other.quat)
        return Pose(self.pos + self.R() @ other.pos, q / np.linalg.norm(q))

    def attrs(self) -> str:
        out = f'pos="{fmt(*self.pos)}"'
        if not self.identity_rotation():
            out += f' quat="{fmt(*self.quat)}"'
        return out


def attr(el: ET.Element, path: str, key: str) -> str:
    """Attribute `key` of the sub-element `path` of `el` (the URDF must have it)."""
    sub = el.find(path)
    if sub is None or sub.get(key) is None:
        raise SystemExit(f"{el.tag} {el.get('name')}: no {path} {key}")
    return str(sub.get(key))


def vec(text: str | None, default: str = "0 0 0") -> np.ndarray:
    return np.array([float(s) for s in (text or default).split()])


def origin(el: ET.Element | None) -> Pose:
    """A URDF <origin>; an all-zero rpy gives the exact identity."""
    if el is None:
        return Pose()
    rpy = vec(el.get("rpy"))
    quat = np.array([1.0, 0.0, 0.0, 0.0]) if not rpy.any() else quat_of_rpy(rpy)
    return Pose(vec(el.get("xyz")), quat)


# ---------------------------------------------------------------- the URDF
@dataclass
class Inertial:
    mass: float
    com: np.ndarray  # in the frame it is given in
    I: np.ndarray  # 3x3 about the CoM, axes of that frame

    def moved(self, pose: Pose) -> Inertial:
        R = pose.R()
        return Inertial(self.mass, pose.pos + R @ self.com, R @ self.I @ R.T)


def parse_inertial(link: ET.Element) -> Inertial | None:
    el = link.find("inertial")
    if el is None or float(attr(el, "mass", "value")) == 0.0:
        return None
    ixx, ixy, ixz, iyy, iyz, izz = (
        float(attr(el, "inertia", k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    )
    I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return Inertial(float(attr(el, "mass", "value")), np.zeros(3), I).moved(origin(el.find("origin")))


def combine(parts: list[Inertial]) -> Inertial:
    """Sum of rigid bodies in one frame (parallel-axis theorem)."""
    m = sum(p.mass for p in parts)
    c = sum((p.mass * p.com for p in parts), np.zeros(3)) / m
    I = np.zeros((3, 3))
    for p in parts:
        d = p.com - c
        I += p.I + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertial(m, c, I)


@dataclass
class Joint:
    name: str
    kind: str
    parent: str
    child: str
    pose: Pose
    axis: np.ndarray
    lower: float
    upper: float
    effort: float


def parse_joints(robot: ET.Element) -> list[Joint]:
    out = []
    for j in robot.findall("joint"):
        lim = j.find("limit")
        out.append(
            Joint(
                name=j.get("name", ""),
                kind=j.get("type", ""),
                parent=attr(j, "parent", "link"),
                child=attr(j, "child", "link"),
                pose=origin(j.find("origin")),
                axis=vec(attr(j, "axis", "xyz") if j.find("axis") is not None else None, "1 0 0"),
                lower=float(lim.get("lower", "nan")) if lim is not None else math.nan,
                upper=float(lim.get("upper", "nan")) if lim is not None else math.nan,
                effort=float(lim.get("effort", "nan")) if lim is not None else math.nan,
            )
        )
    return out


def stl_vertices(path: Path) -> np.ndarray:
    data = path.read_bytes()
    if data[:5] == b"solid" and b"facet" in data[:512]:
        text = data.decode("ascii", "replace").split()
        idx = [i for i, t in enumerate(text) if t == "vertex"]
        return np.array([[float(text[i + k]) for k in (1, 2, 3)] for i in idx])
    n = struct.unpack("<I", data[80:84])[0]
    rec = np.dtype([("n", "<3f4"), ("v", "<9f4"), ("a", "<u2")])
    return np.frombuffer(data[84 : 84 + rec.itemsize * n], dtype=rec)["v"].reshape(-1, 3).astype(float)


def collision_boxes(link: ET.Element, data: Path) -> list[tuple[Pose, np.ndarray]]:
    """(pose in the link frame, half sizes) of a box around each collision geometry of the link."""
    out = []
    for col in link.findall("collision"):
        o = origin(col.find("origin"))
        geometry = col.find("geometry")
        if geometry is None or not len(geometry):
            continue
        g = geometry[0]
        if g.tag == "mesh":
            fn = g.get("filename", "")
            assert fn.startswith(PACKAGE), fn
            v = stl_vertices(data / fn[len(PACKAGE) :]) * vec(g.get("scale"), "1 1 1")
            lo, hi = v.min(0), v.max(0)
            out.append((o * Pose((lo + hi) / 2), (hi - lo) / 2))
        elif g.tag == "box":
            out.append((o, vec(g.get("size")) / 2))
        elif g.tag == "cylinder":
            r, h = float(g.get("radius", "0")), float(g.get("length", "0"))
            out.append((o, np.array([r, r, h / 2])))
        elif g.tag == "sphere":
            r = float(g.get("radius", "0"))
            out.append((o, np.array([r, r, r])))
    return out


# ---------------------------------------------------------------- the MJCF tree
@dataclass
class Body:
    name: str
    pose: Pose  # in the parent body
    joint: Joint | None
    inertial: Inertial
    boxes: list[tuple[Pose, np.ndarray]]
    sites: list[tuple[str, Pose]]
    foot: tuple[str, Pose] | None = None  # sole site of a foot
    children: list[Body] = field(default_factory=list)


def build_tree(urdf: ET.Element, data: Path) -> Body:
    links = {str(ln.get("name")): ln for ln in urdf.findall("link")}
    joints = parse_joints(urdf)
    by_parent: dict[str, list[Joint]] = {}
    for j in joints:
        by_parent.setdefault(j.parent, []).append(j)
    children = {j.child for j in joints}
    (root,) = [n for n in links if n not in children]

    def body(link: str, pose: Pose, joint: Joint | None) -> Body:
        members = [(link, Pose())]  # the link and the links fixed to it, with their pose in it
        moving: list[tuple[Joint, Pose]] = []
        k = 0
        while k < len(members):
            name, p = members[k]
            for j in by_parent.get(name, []):
                if j.kind == "fixed":
                    members.append((j.child, p * j.pose))
                else:
                    if j.kind != "revolute":
                        raise SystemExit(f"joint {j.name}: type {j.kind} not supported")
                    moving.append((j, p * j.pose))
            k += 1
        parts = [(i.moved(p), p) for n, p in members if (i := parse_inertial(links[n])) is not None]
        if len(parts) == 1 and parts[0][1].identity_rotation() and not parts[0][1].pos.any():
            inertial = parts[0][0]  # one link's own inertial: the URDF's numbers, unchanged
        else:
            inertial = combine([i for i, _ in parts])
        sites = [(n, p) for n, p in members if n in SITES]
        foot = next(((n, p) for n, p in sites if n in FEET.values()), None)
        boxes = (
            []
            if foot
            else [(p * bp, half) for n, p in members for bp, half in collision_boxes(links[n], data)]
        )
        b = Body(link, pose, joint, inertial, boxes, sites, foot)
        b.children = [body(j.child, p, j) for j, p in moving]
        return b

    return body(root, Pose(), None)


def joint_list(b: Body) -> list[Joint]:
    out = [b.joint] if b.joint else []
    for c in b.children:
        out += joint_list(c)
    return out


def body_lines(b: Body, depth: int, cfg: dict, armature: dict[str, float], base_z: float) -> list[str]:
    ind = "  " * depth
    pose = Pose(np.array([0.0, 0.0, base_z])) if b.joint is None else b.pose
    out = [f'{ind}<body name="{b.name}" {pose.attrs()}>']
    if b.joint is None:
        out.append(f'{ind}  <freejoint name="{ROOT_JOINT}"/>')
    else:
        j = b.joint
        arm = f' armature="{fmt(armature[j.name])}"' if armature.get(j.name) else ""
        out.append(
            f'{ind}  <joint name="{j.name}" type="hinge" axis="{fmt(*j.axis)}" range="{fmt(j.lower, j.upper)}"{arm}/>'
        )
    i = b.inertial
    I = i.I
    out.append(
        f'{ind}  <inertial pos="{fmt(*i.com)}" mass="{fmt(i.mass)}" '
        f'fullinertia="{fmt(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])}"/>'
    )
    for k, (p, half) in enumerate(b.boxes):
        rq = f' quat="{fmt_geom(*p.quat)}"' if not p.identity_rotation() else ""
        out.append(
            f'{ind}  <geom name="{b.name}_box{k}" type="box" size="{fmt_geom(*half)}" '
            f'pos="{fmt_geom(*p.pos)}"{rq} {NO_CONTACT}/>'
        )
    if b.foot is not None:
        site, p = b.foot
        (contact,) = [c for c, s in FEET.items() if s == site]
        rect = cfg["contacts"][contact]
        assert rect["frame"] == site and p.identity_rotation(), (rect, site)
        (x0, x1), (y0, y1) = rect["x"], rect["y"]
        centre = p.pos + np.array([(x0 + x1) / 2, (y0 + y1) / 2, FOOT_THICK / 2])
        size = ((x1 - x0) / 2, (y1 - y0) / 2, FOOT_THICK / 2)
        out.append(
            f'{ind}  <geom name="foot_{contact}" type="box" size="{fmt(*size)}" pos="{fmt(*centre)}" {FOOT_CONTACT}/>'
        )
    for name, p in b.sites:
        out.append(f'{ind}  <site name="{name}" {p.attrs()} size="0.01"/>')
    for c in b.children:
        out.extend(body_lines(c, depth + 1, cfg, armature, base_z))
    out.append(f"{ind}</body>")
    return out


def sole_height(b: Body, above: Pose = Pose()) -> list[float]:
    """z of the sole sites in the root frame, every joint at zero."""
    here = above * b.pose if b.joint is not None else Pose()
    out = [float((here * p).pos[2]) for n, p in b.sites if n in FEET.values()]
    for c in b.children:
        out += sole_height(c, here)
    return out


def rotor_armature(srdf: ET.Element) -> dict[str, float]:
    """armature = rotor inertia × gear ratio² (the SRDF's rotor_params, as pin.loadRotorParameters)."""
    out = {}
    for j in srdf.iter("joint"):
        if j.get("mass") is not None and j.get("gear_ratio") is not None:
            out[j.get("name", "")] = float(j.get("mass", "0")) * float(j.get("gear_ratio", "0")) ** 2
    return out


def robot_xml(tree: Body, cfg: dict, armature: dict[str, float], digest: str) -> str:
    soles = sole_height(tree)
    assert len(soles) == 2 and soles[0] == soles[1], soles
    lines = [
        "<!-- Generated by robots/talos/generate.py from example-robot-data 6.0.0 talos_data/"
        f"{URDF} (sha256 {digest}); do not edit by hand. -->",
        '<mujoco model="talos">',
        '  <compiler angle="radian"/>',
        "  <worldbody>",
    ]
    lines += body_lines(tree, 2, cfg, armature, -soles[0])
    lines += ["  </worldbody>", "</mujoco>", ""]
    return "\n".join(lines)


def scene_xml(tree: Body, cfg: dict) -> str:
    tau, locked = cfg["torque_limits"], cfg["locked_joints"]
    joints = joint_list(tree)
    actuated = [j for j in joints if j.name not in locked]
    if {j.name for j in actuated} != set(tau):
        raise SystemExit(
            f"robot.yaml torque_limits {sorted(tau)} != actuated joints {sorted(j.name for j in actuated)}"
        )
    bad = [j.name for j in actuated if float(tau[j.name]) != j.effort]
    if bad:
        raise SystemExit(f"robot.yaml torque_limits differ from the URDF's efforts for {bad}")
    lines = [
        "<!-- Generated by robots/talos/generate.py; do not edit by hand. MuJoCo only. -->",
        '<mujoco model="talos_scene">',
        '  <include file="talos.xml"/>',
        '  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>',
        "  <worldbody>",
        '    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>',
        '    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="1"'
        ' friction="1 0.005 0.0001"/>',
        "  </worldbody>",
        "  <actuator>",
    ]
    for j in actuated:
        t = float(tau[j.name])
        lines.append(
            f'    <motor name="{j.name}" joint="{j.name}" gear="1" ctrllimited="true" ctrlrange="{fmt(-t, t)}"/>'
        )
    lines += ["  </actuator>", "  <equality>"]
    for j, v in locked.items():
        lines.append(f'    <joint name="lock_{j}" joint1="{j}" polycoef="{fmt(float(v), 0, 0, 0, 0)}"/>')
    lines += ["  </equality>", "</mujoco>", ""]
    return "\n".join(lines)


def default_data() -> Path:
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        return Path(str(distribution(DIST).locate_file(DATA_IN_DIST)))
    except PackageNotFoundError:
        raise SystemExit(
            f"{DIST} is not installed: pip install 'example-robot-data==6.0.0' (or pass --data)"
        ) from None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE, help="output directory (default: next to this script)")
    ap.add_argument("--data", type=Path, default=None, help="example-robot-data's talos_data folder")
    args = ap.parse_args()
    data = args.data or default_data()
    cfg = yaml.safe_load((HERE / "robot.yaml").read_text())
    urdf_bytes = (data / URDF).read_bytes()
    tree = build_tree(ET.fromstring(urdf_bytes), data)
    armature = rotor_armature(ET.parse(data / SRDF).getroot())
    digest = hashlib.sha256(urdf_bytes).hexdigest()[:16]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "talos.xml").write_text(robot_xml(tree, cfg, armature, digest))
    (args.out / "scene.xml").write_text(scene_xml(tree, cfg))


if __name__ == "__main__":
    main()
