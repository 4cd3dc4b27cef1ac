"""robots/<name>/robot.yaml → RobotSpec: the one parser of a robot file (no engine is loaded here).

Schema (keys marked * are required; unknown keys are errors, every error is a ModelError
``file:line: field.path: what is wrong``)::

    name*: toro                      # must equal the folder's name
    description: ...                 # free text
    robot_file*: toro.xml            # MJCF loaded unchanged by pinocchio (controller) and MuJoCo
    scene_file*: scene.xml           # MuJoCo only: includes robot_file, adds floor, options, motors
    frames*:                         # role → the robot's frame (an MJCF site) that plays it;
      hand_r: hand_r                 # quantity and column names use the role, never the site name
      hand_l: hand_l                 # roles: ROLES
    contacts*:                       # the default contact set, in the QP's order (model/contacts.py)
      sole_r: {frame*: sole_r, x*: [-0.07, 0.13], y*: [-0.045, 0.045], mu: 0.4, f_min: 50.0}
    gains: {K_pose: 10}              # this robot's defaults instead of the paper's Table II
                                     # (names and shapes as control/params.Gains; checked there)
    locked_joints: {neck_z: 0.0}     # joints the controller model fixes at a value [rad]
    torque_limits*: {r_hip_z: 130.0} # N·m > 0, one per actuated joint (every joint not locked)
    standing_posture: {r_knee_y: 1.0}  # rad; joints not named stand at 0
    hand_payload: 5.0                # 0 < kg <= MAX_MASS (200): the load each hand carries in the paper's
                                     # load experiments; a scenario's load `mass: {hand_payload: k}`
                                     # is k times it (experiment/scenario.py). Optional: without it,
                                     # a scenario must give such loads in kg

`load_spec` reads robot.yaml alone (the scenario reader uses it). `check_mjcf_names` checks the spec
against the names in the robot file's XML (`RobotSpec.mjcf_names`, no engine): every frame and
contact frame is a site, no two of them share a site; every joint named in `locked_joints`,
`torque_limits` and `standing_posture` is a joint of the robot file, the torque limits name each
joint that is not locked, exactly once; both XML files are well-formed. model/robot.py's
`load_robot` calls it before it loads the engines, then checks what needs the compiled models (the
scene loads and has a motor per joint, the posture is within the joint ranges, the minimum contact
forces are below the weight), naming the same file:line through `RobotSpec.where`.
"""

from __future__ import annotations

import hashlib
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from yaml.nodes import MappingNode, Node, SequenceNode

from hwbc_cli.errors import ModelError
from hwbc_cli.model.contacts import Contact, ContactSet
from hwbc_cli.yamlnodes import NAME_RE, NodeReader, compose_file, join

ROLES = ("hand_r", "hand_l")  # the interaction frames a scenario can address (hand_r_pos_err …)
DEFAULT_MU = 0.4  # Table II
DEFAULT_F_MIN = 50.0  # N, Table II
# kg: the largest mass a robot file or a scenario can hang on a robot (a load, hand_payload): more than
# twice a full-size humanoid's mass, more than a humanoid holds (robot.yaml does not state the robot's
# mass, the engines compute it). experiment/scenario.py bounds its loads with it.
MAX_MASS = 200.0
MAX_BYTES = 1_000_000
_TOP_KEYS = (
    "name", "description", "robot_file", "scene_file", "frames", "contacts", "gains",
    "locked_joints", "torque_limits", "standing_posture", "hand_payload",
)  # fmt: skip
_REQUIRED = ("name", "robot_file", "scene_file", "frames", "contacts", "torque_limits")


def robots_dir() -> Path:
    """robots/ of this checkout, or $HWBC_ROBOTS."""
    env = os.environ.get("HWBC_ROBOTS")
    return Path(env) if env else Path(__file__).resolve().parents[2] / "robots"


def available_robots(root: Path | None = None) -> list[str]:
    root = root or robots_dir()
    return sorted(p.parent.name for p in root.glob("*/robot.yaml"))


def robot_folders(root: Path | None = None) -> list[str]:
    """Every folder of the robots folder that should be a robot (hidden and _-prefixed ones, such
    as __pycache__, excluded), with or without robot.yaml: `hwbc list` loads each one."""
    root = root or robots_dir()
    if not root.is_dir():
        return []
    return sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith((".", "_")))


@dataclass(frozen=True, eq=False)
class RobotSpec:
    """robot.yaml, checked and typed. Joint-keyed tables keep the file's order."""

    name: str
    path: Path  # the robot.yaml
    description: str
    robot_file: Path
    scene_file: Path
    frames: dict[str, str]  # role → site name
    contacts: ContactSet
    gains: dict[str, float | tuple[float, ...]]
    locked_joints: dict[str, float]
    torque_limits: dict[str, float]
    standing_posture: dict[str, float]
    lines: dict[str, int] = field(repr=False)  # field path → line in robot.yaml
    hand_payload: float | None = None  # kg: the load per hand of the paper's load experiments, if given
    # every other file the two MJCF files load (includes, meshes, textures...), in the robot folder
    extra_files: tuple[Path, ...] = field(default=(), repr=False)

    def where(self, path: str) -> str:
        """``file:line: path`` for a message about a field of this file."""
        line = self.lines.get(path, self.lines.get(path.split(".")[0], 1))
        return f"{self.path}:{line}: {path}"

    @cached_property
    def digest(self) -> str:
        """sha256 over robot.yaml, the robot file, the scene file and every file they include or load
        (`extra_files`): what a run's results depend on."""
        h = hashlib.sha256()
        for p in (self.path, self.robot_file, self.scene_file, *self.extra_files):
            h.update(p.read_bytes())
        return h.hexdigest()[:16]

    @cached_property
    def mjcf_names(self) -> dict[str, tuple[str, ...]]:
        """Names of the robot file's sites, bodies and joints (read from the XML and the files it
        includes, without an engine), in document order. "joint": the joints of the bodies that
        are not free or ball joints (the ones pinocchio and the scene's motors address by name)."""
        elements = _mjcf_elements(self.robot_file, self.where("robot_file"))
        out = {
            kind: tuple(e.get("name", "") for e in elements if e.tag == kind and e.get("name"))
            for kind in ("site", "body")
        }
        out["joint"] = tuple(
            name
            for body in elements
            if body.tag == "body"
            for j in body.findall("joint")
            if (name := j.get("name")) and j.get("type", "hinge") not in ("free", "ball")
        )
        return out


def _mjcf_elements(path: Path, where: str, depth: int = 0) -> list[ET.Element]:
    """Every element of the MJCF file `path` and of the files it <include>s (relative to its folder),
    in document order; an unreadable or malformed file is a ModelError at `where`."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{where}: {path.name} is not well-formed XML: {exc}") from None
    except OSError as exc:
        raise ModelError(f"{where}: cannot read {path}: {exc.strerror or exc}") from None
    out: list[ET.Element] = []
    for e in root.iter():
        out.append(e)
        if e.tag == "include" and e.get("file") and depth < 8:
            out += _mjcf_elements(path.parent / str(e.get("file")), where, depth + 1)
    return out


def load_spec(name: str, root: Path | None = None) -> RobotSpec:
    """Parse robots/<name>/robot.yaml. An unknown robot is an error that lists the known ones."""
    root = root or robots_dir()
    path = root / name / "robot.yaml"
    if not (NAME_RE.match(name) and path.parent.is_dir()):
        known = ", ".join(available_robots(root)) or "none"
        raise ModelError(f"unknown robot '{name[:40]}' (robots in {root}: {known})")
    if not path.exists():
        raise ModelError(f"{path}: no such file (a robot folder holds its robot.yaml)")
    if not _outside_allowed() and not _inside(path.parent, path):
        raise ModelError(f"{path}: a link to a file outside the robot folder {path.parent} ({_ALLOW})")
    try:  # the spec of these very bytes was read before: YAML's parser is most of a robot's load
        key = (str(path.resolve()), name, path.read_bytes())
    except OSError:  # compose_file says why
        key = None
    if key is not None and (hit := _SPECS.get(key)) is not None and hit[1] == _contents(hit[0]):
        return hit[0]  # robot.yaml and every file it loads are as they were
    node = compose_file(path, str(path), MAX_BYTES, ModelError)
    if node is None:
        raise ModelError(f"{path}:1: (top level): the file is empty; expected keys {', '.join(_REQUIRED)}")
    spec = _SpecReader(str(path)).spec(node, path, name)
    if key is not None and len(key[2]) <= MAX_BYTES:
        if len(_SPECS) >= 16:  # a few robots per process; the oldest goes
            del _SPECS[next(iter(_SPECS))]
        _SPECS[key] = (spec, _contents(spec))
    return spec


def _contents(spec: RobotSpec) -> tuple[bytes, ...] | None:
    """The bytes of every file a spec loads besides robot.yaml (None if one cannot be read)."""
    try:
        return tuple(p.read_bytes() for p in (spec.robot_file, spec.scene_file, *spec.extra_files))
    except OSError:
        return None


# load_spec's: (file, name, its bytes) → (spec, the bytes of the files it loads)
_SPECS: dict[tuple[str, str, bytes], tuple[RobotSpec, tuple[bytes, ...] | None]] = {}


class _SpecReader(NodeReader):
    error = ModelError
    kind = "robot"

    def __init__(self, file: str) -> None:
        super().__init__(file)
        self.lines: dict[str, int] = {}

    def _mark(self, node: Node, path: str) -> Node:
        self.lines[path] = node.start_mark.line + 1
        return node

    def spec(self, root: Node, path: Path, folder_name: str) -> RobotSpec:
        top = self.mapping(root, "", _TOP_KEYS, _REQUIRED)
        for k, _ in root.value:  # a section's messages point at its key's line
            self._mark(k, k.value)
        name = self.string(top["name"], "name")
        if name != folder_name:
            self.fail(top["name"], "name", f"{name!r} differs from the folder's name {folder_name!r}")
        folder = path.parent
        files = {}
        for key in ("robot_file", "scene_file"):
            files[key] = folder / self.string(top[key], key)
            if not _outside_allowed() and not _inside(folder, files[key]):
                self.fail(top[key], key, f"{files[key]} is outside the robot folder {folder} ({_ALLOW})")
            if not files[key].is_file():
                self.fail(top[key], key, f"no such file {files[key]}")
        frames = {}
        for role, v in self.mapping(top["frames"], "frames", ROLES, ROLES, what="role").items():
            frames[role] = self.string(self._mark(v, join("frames", role)), join("frames", role))
        return RobotSpec(
            name=name,
            path=path,
            description=self.string(top["description"], "description") if "description" in top else "",
            robot_file=files["robot_file"],
            scene_file=files["scene_file"],
            frames=frames,
            contacts=self.contacts(top["contacts"]),
            gains=self.gains(top["gains"]) if "gains" in top else {},
            locked_joints=self.table(top, "locked_joints", None),
            torque_limits=self.table(top, "torque_limits", 0.0),
            standing_posture=self.table(top, "standing_posture", None),
            lines=self.lines,
            hand_payload=self.payload(top["hand_payload"]) if "hand_payload" in top else None,
            extra_files=loaded_files(folder, (files["robot_file"], files["scene_file"])),
        )

    def payload(self, node: Node) -> float:
        """hand_payload: 0 < kg <= MAX_MASS."""
        why = "the load each hand carries in the paper's load experiments; no scenario hangs more"
        return self.number(node, "hand_payload", 0.0, strict=True, high=MAX_MASS, unit="kg", why=why)

    def contacts(self, node: Node) -> ContactSet:
        if not isinstance(node, MappingNode) or not node.value:
            self.fail(node, "contacts", "expected a non-empty mapping name: {frame, x, y, mu, f_min}")
        names = [k.value for k, _ in node.value]
        out = []
        for name, v in self.mapping(node, "contacts", names, what="contact").items():
            p = join("contacts", name)
            if not NAME_RE.match(name):
                self.fail(v, p, "a contact name is a letter or _, then letters, digits, _ or -")
            e = self.mapping(self._mark(v, p), p, ("frame", "x", "y", "mu", "f_min"), ("frame", "x", "y"))
            for k, node_k in e.items():
                self._mark(node_k, join(p, k))
            x, y = (self.vector(e[k], join(p, k), 2) for k in ("x", "y"))
            for k, (lo, hi) in (("x", x), ("y", y)):
                if not lo < 0.0 < hi:
                    self.fail(e[k], join(p, k), f"[{lo:g}, {hi:g}] must contain the frame origin strictly")
            out.append(
                Contact(
                    name=name,
                    frame=self.string(self._mark(e["frame"], join(p, "frame")), join(p, "frame")),
                    x=(x[0], x[1]),
                    y=(y[0], y[1]),
                    mu=self.number(e["mu"], join(p, "mu"), 0.0, strict=True) if "mu" in e else DEFAULT_MU,
                    f_min=self.number(e["f_min"], join(p, "f_min"), 0.0) if "f_min" in e else DEFAULT_F_MIN,
                )
            )
        return ContactSet(tuple(out))

    def gains(self, node: Node) -> dict[str, float | tuple[float, ...]]:
        if not isinstance(node, MappingNode):
            self.fail(node, "gains", "expected a mapping of gain names (control/params.Gains) to values")
        names = [k.value for k, _ in node.value]
        out: dict[str, float | tuple[float, ...]] = {}
        for k, v in self.mapping(node, "gains", names).items():
            p = join("gains", k)
            self._mark(v, p)
            out[k] = self.vector(v, p, 3, 0.0) if isinstance(v, SequenceNode) else self.number(v, p, 0.0)
        return out

    def table(self, top: dict[str, Node], key: str, low: float | None) -> dict[str, float]:
        """A joint-name → number mapping (> low if low is given)."""
        if key not in top:
            return {}
        node = top[key]
        if isinstance(node, MappingNode) and not node.value:
            return {}
        if not isinstance(node, MappingNode):
            if getattr(node, "tag", "").endswith(":null"):
                return {}
            self.fail(node, key, "expected a mapping joint name: number")
        names = [k.value for k, _ in node.value]
        return {
            j: self.number(self._mark(v, join(key, j)), join(key, j), low, strict=low is not None)
            for j, v in self.mapping(node, key, names, what="joint").items()
        }


OUTSIDE_ENV = "HWBC_ROBOT_FILES_OUTSIDE"  # =1: a robot's files may lie outside its folder
_ALLOW = f"a robot's files stay in its folder; {OUTSIDE_ENV}=1 allows files elsewhere"
_DIRS = ("meshdir", "texturedir", "assetdir")  # <compiler> attributes: folders of the asset files


def _outside_allowed() -> bool:
    return os.environ.get(OUTSIDE_ENV, "") == "1"


def _inside(folder: Path, path: Path) -> bool:
    """Whether path, with every link resolved, lies in folder (links resolved too)."""
    root, real = os.path.realpath(folder), os.path.realpath(path)
    return real == root or real.startswith(root + os.sep)


def _starts(path: Path) -> list[tuple[str, dict[str, str], int]]:
    """(tag, attributes, line) of every element of an XML file (malformed: no elements; the
    well-formedness check of check_mjcf_names names the file)."""
    import xml.parsers.expat

    out: list[tuple[str, dict[str, str], int]] = []
    parser = xml.parsers.expat.ParserCreate()
    parser.StartElementHandler = lambda tag, attrs: out.append((tag, attrs, parser.CurrentLineNumber))
    try:
        with open(path, "rb") as fh:
            parser.ParseFile(fh)
    except (OSError, xml.parsers.expat.ExpatError):
        return []
    return out


def loaded_files(folder: Path, mains: tuple[Path, ...]) -> tuple[Path, ...]:
    """Every file the MJCF files `mains` include or load (meshes, textures, height fields, skins, of
    them and of their includes), that exists, sorted, without the mains. Each must lie in the robot
    folder (links resolved) unless HWBC_ROBOT_FILES_OUTSIDE=1: ModelError ``file:line`` otherwise. A
    name is checked against every folder an engine may resolve it from (the including file's, the
    main file's, meshdir, texturedir, assetdir)."""
    found: set[Path] = set()
    for main in mains:
        todo, seen = [main], set[Path]()
        while todo and len(seen) < 64:
            xml = todo.pop()
            if xml in seen:
                continue
            seen.add(xml)
            elements = _starts(xml)
            dirs = [main.parent / a[k] for t, a, _ in elements if t == "compiler" for k in _DIRS if a.get(k)]
            for tag, attrs, line in elements:
                for key, value in attrs.items():
                    if tag == "compiler" and key in _DIRS:
                        _confined(folder, xml, line, f'{key}="{value}"', [main.parent / value])
                    elif key.startswith("file") and value:
                        bases = [xml.parent, main.parent, *dirs]
                        _confined(folder, xml, line, f'<{tag} {key}="{value}">', [b / value for b in bases])
                        found.update(p for b in bases if (p := b / value).is_file())
                        if tag == "include":
                            todo += [p for b in (xml.parent, main.parent) if (p := b / value).is_file()]
    resolved = {Path(os.path.realpath(p)) for p in found} - {Path(os.path.realpath(m)) for m in mains}
    return tuple(sorted(resolved))


def _confined(folder: Path, xml: Path, line: int, what: str, candidates: list[Path]) -> None:
    if _outside_allowed():
        return
    for p in candidates:
        if not _inside(folder, p):
            raise ModelError(f"{xml}:{line}: {what} points outside the robot folder {folder} ({_ALLOW})")


def check_mjcf_names(spec: RobotSpec) -> None:
    """The spec's site and joint names against the robot file's XML (no engine), and the scene file
    is well-formed XML; a ModelError naming robot.yaml's file:line and field otherwise."""
    names, file = spec.mjcf_names, spec.robot_file.name
    _mjcf_elements(spec.scene_file, spec.where("scene_file"))
    sites, joints = names["site"], names["joint"]
    used: dict[str, str] = {}  # site → the field that claimed it first: contacts, then roles
    claims = [(f"contacts.{c.name}.frame", c.frame) for c in spec.contacts]
    claims += [(f"frames.{role}", site) for role, site in spec.frames.items()]
    for path, site in claims:
        if site not in sites:
            hint = f"; '{site}' is a body: add a site to it" if site in names["body"] else ""
            raise ModelError(f"{spec.where(path)}: no site '{site}' (sites: {', '.join(sites)}){hint}")
        if site in used:
            raise ModelError(
                f"{spec.where(path)}: site '{site}' is already the frame of {used[site]}; "
                "every role and contact needs a site of its own"
            )
        used[site] = path
    known = ", ".join(joints)
    for j in spec.locked_joints:
        if j not in joints:
            raise ModelError(
                f"{spec.where(f'locked_joints.{j}')}: no joint '{j}' in {file} (joints: {known})"
            )
    for j in spec.torque_limits:
        if j not in joints:
            raise ModelError(
                f"{spec.where(f'torque_limits.{j}')}: no joint '{j}' in {file} (joints: {known})"
            )
        if j in spec.locked_joints:
            raise ModelError(
                f"{spec.where(f'torque_limits.{j}')}: '{j}' is locked (locked_joints), so it has no torque limit"
            )
    actuated = [j for j in joints if j not in spec.locked_joints]
    missing = [j for j in actuated if j not in spec.torque_limits]
    if missing:
        raise ModelError(
            f"{spec.where('torque_limits')}: one limit per actuated joint; missing {missing} "
            "(or lock them in locked_joints)"
        )
    unknown = [j for j in spec.standing_posture if j not in joints]
    if unknown:
        raise ModelError(
            f"{spec.where('standing_posture')}: unknown joints {unknown} (joints: {', '.join(actuated)})"
        )
    locked = [j for j in spec.standing_posture if j in spec.locked_joints]
    if locked:
        raise ModelError(
            f"{spec.where('standing_posture')}: locked joints {locked} stand at their locked_joints value; "
            "remove them here"
        )
