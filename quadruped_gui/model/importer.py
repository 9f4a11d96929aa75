"""Import a robot file, URDF or MJCF, as a ``robot.Robot`` (the standard library's XML and numpy).

``import_robot(path, feet=…, pose=…)`` reads the file without its meshes (a ``package://``
path that does not resolve is never opened), builds the kinematic tree, finds the four legs
(chains of three revolute joints from the base to a foot) or takes the feet named by the
caller, poses the robot at its standing pose (a keyframe, the joint values given, or the rule
below), and computes what ``robot.Robot`` holds (docs/robots.md):

* **mass and inertia**: Σ mᵢ and, about the composite CoM in the base frame,
  ``Σ Rᵢ Iᵢ Rᵢᵀ + mᵢ (|rᵢ|² 1 − rᵢ rᵢᵀ)`` with each link's inertial origin and rotation
  applied, at the standing pose with the base at the origin, unrotated;
* **legs**: the hips (hip abduction joints) relative to the CoM, the geometry read at the
  maker's zero pose (every joint at 0), the maker's joints mapped to ours (``haa`` about x,
  ``hfe`` and ``kfe`` about y: sign and offset per joint), ranges, torque and speed limits,
  the feet at the standing pose and the foot radius (a sphere at the foot, else 0);
* **stand_height**: the CoM's height above the lowest foot contact.

The foot of a leg found by the importer is, below its knee and rigidly attached to the shank:
a link, body, site or geom named like ``*foot*`` (a sphere geom first), else the sphere geom
farthest from the knee, else the last link of the chain when it is not the knee's own link.

**The standing pose** without a keyframe or ``pose``: each leg with its abduction at the
maker's zero, its knee bent as at the maker's zero pose when that is bent (by at least
``BENT``), else at the middle of the knee's range when that range excludes a straight knee,
and its hip flexion set so that the foot lies below the hip; a leg with neither is refused,
asking for ``pose``.

Every refusal is an ``errors.InputError`` of one line naming what is at fault (the link, the
joint, the foot, the line of malformed XML).
"""

from __future__ import annotations

import difflib
import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..srbd import LEGS
from .kinematics import STRETCH_TOL, foot_position
from .robot import MAKER_LEG_NAMES, SIDE, Joint, Leg, Robot, robot_from_dict, robot_to_dict

#: A knee at the maker's zero pose bent by at least this (rad) is kept bent in the default pose.
BENT = 0.15
#: How far (rad, as 1 − |cos|) a joint's axis may lie off the base's x or y axis.
AXIS_TOL = 1e-4
#: The largest difference, m, between the leg model's foot and the file's at the standing pose.
FIT_TOL = 1e-5
FOOT_WORD = re.compile("foot|toe", re.IGNORECASE)
KEYFRAME_WORDS = ("home", "stand", "standing", "default", "init")
#: MJCF's actuator elements: in a default class they all set the one actuator default.
ACTUATOR_TAGS = ("general", "motor", "position", "velocity", "intvelocity", "damper", "cylinder", "muscle",
                 "adhesion")


# --------------------------------------------------------------------------------------
# The kinematic tree, whatever the format.

@dataclass
class _Joint:
    """A moving joint: ``kind`` "revolute" (hinge), "prismatic", "ball" or "free"; ``anchor``
    and ``axis`` in its link's frame (after the link's fixed origin); limits in the maker's
    units (rad); ``ref`` the angle at which the link sits at its origin (MJCF)."""

    name: str
    kind: str
    anchor: np.ndarray
    axis: np.ndarray
    lower: float | None = None
    upper: float | None = None
    torque: float | None = None
    speed: float | None = None
    ref: float = 0.0
    qposadr: int = -1
    torque_source: str = ""


@dataclass
class _Link:
    """A link (URDF) or body (MJCF): its parent's index (−1 for a root), the fixed transform
    ``origin`` (4, 4) from the parent's frame, its joints (none: welded to its parent), its
    inertia (``mass``, ``com`` and ``inertia`` (3, 3) about the com, link frame), its spheres
    (name, centre, radius) and sites (name, centre)."""

    name: str
    parent: int
    origin: np.ndarray
    joints: list = field(default_factory=list)
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    has_inertial: bool = False
    spheres: list = field(default_factory=list)
    sites: list = field(default_factory=list)
    geoms_without_inertial: bool = False  # MJCF: inertia left to the geoms


@dataclass
class _Tree:
    fmt: str
    name: str
    links: list
    base: int
    keyframes: dict = field(default_factory=dict)  # name -> qpos (MJCF)
    nq: int = 0

    def children(self, i: int) -> list[int]:
        return [k for k, link in enumerate(self.links) if link.parent == i]

    def joint(self, name: str):
        for link in self.links:
            for j in link.joints:
                if j.name == name:
                    return j
        return None

    def joint_names(self) -> list[str]:
        return [j.name for link in self.links for j in link.joints if j.kind != "free"]


def _rot_axis(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _transform(R=None, p=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF's roll-pitch-yaw: Rz(y) · Ry(p) · Rx(r)."""
    return _rot_axis((0, 0, 1), y) @ _rot_axis((0, 1, 0), p) @ _rot_axis((1, 0, 0), r)


def _joint_motion(j: _Joint, q: float) -> np.ndarray:
    if j.kind == "revolute":
        R = _rot_axis(j.axis, q - j.ref)
        return _transform(R, j.anchor - R @ j.anchor)
    if j.kind == "prismatic":
        return _transform(p=j.axis / np.linalg.norm(j.axis) * (q - j.ref))
    return np.eye(4)  # ball and free joints at their zero


def _frames(tree: _Tree, q: dict) -> dict[int, np.ndarray]:
    """Each link's frame (4, 4) in the base's frame, for the joint values ``q`` (name -> value;
    missing ones at 0), the base at the origin; only the base's subtree."""
    out = {tree.base: np.eye(4)}
    order = _subtree(tree, tree.base)
    for i in order[1:]:
        link = tree.links[i]
        T = out[link.parent] @ link.origin
        for j in link.joints:
            T = T @ _joint_motion(j, q.get(j.name, 0.0))
        out[i] = T
    return out


def _subtree(tree: _Tree, root: int) -> list[int]:
    kids: dict[int, list[int]] = {}
    for k, link in enumerate(tree.links):
        kids.setdefault(link.parent, []).append(k)
    out, stack = [], [root]
    while stack:
        i = stack.pop()
        out.append(i)
        stack.extend(reversed(kids.get(i, [])))
    return out


def _joint_frame(tree: _Tree, frames: dict, i: int, k: int, q: dict) -> np.ndarray:
    """The frame (4, 4) in which joint ``k`` of link ``i`` turns (the joints before it applied)."""
    link = tree.links[i]
    T = frames[link.parent] @ link.origin
    for j in link.joints[:k]:
        T = T @ _joint_motion(j, q.get(j.name, 0.0))
    return T


# --------------------------------------------------------------------------------------
# Reading XML.

def _numbers(text, what: str, n: int | None = None) -> list[float]:
    try:
        values = [float(v) for v in str(text).split()]
    except ValueError:
        raise InputError(f"{what}: expected numbers, got {text!r}") from None
    if n is not None and len(values) != n:
        raise InputError(f"{what}: expected {n} numbers, got {text!r}")
    return values


def _parse_xml(path: Path) -> ET.Element:
    try:
        text = path.read_bytes()
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror or e})") from None
    try:
        return ET.fromstring(text)
    except ET.ParseError as e:
        line, column = e.position
        message = str(e).split(":")[0]
        raise InputError(f"{path.name}: malformed XML (line {line}, column {column + 1}: {message})") from None


def _check_inertia(name: str, mass: float, I: np.ndarray, what: str) -> None:
    if not math.isfinite(mass) or mass < 0:
        raise InputError(f"{what} {name}: mass must be at least 0, got {mass:g} kg")
    if mass > 0:
        eig = np.linalg.eigvalsh(I)
        if eig.min() <= 0:
            raise InputError(f"{what} {name}: inertia is not positive definite (eigenvalues "
                             f"{', '.join(f'{v:.4g}' for v in eig)} kg·m²)")


# URDF ---------------------------------------------------------------------------------

def _urdf_origin(el) -> np.ndarray:
    o = el.find("origin") if el is not None else None
    if o is None:
        return np.eye(4)
    xyz = _numbers(o.get("xyz", "0 0 0"), "origin xyz", 3)
    rpy = _numbers(o.get("rpy", "0 0 0"), "origin rpy", 3)
    return _transform(_rpy(*rpy), xyz)


def _read_urdf(root: ET.Element, path: Path) -> _Tree:
    links, index = [], {}
    for el in root.findall("link"):
        name = el.get("name", "")
        link = _Link(name=name, parent=-1, origin=np.eye(4))
        inertial = el.find("inertial")
        if inertial is not None:
            T = _urdf_origin(inertial)
            m = inertial.find("mass")
            mass = float(m.get("value", "0")) if m is not None else 0.0
            it = inertial.find("inertia")
            g = (lambda k: float(it.get(k, "0"))) if it is not None else (lambda k: 0.0)
            I = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")],
                          [g("ixz"), g("iyz"), g("izz")]])
            _check_inertia(name, mass, I, "link")
            R = T[:3, :3]
            link.mass, link.com, link.inertia, link.has_inertial = mass, T[:3, 3], R @ I @ R.T, True
        for c in el.findall("collision"):
            s = c.find("geometry/sphere")
            if s is not None:
                link.spheres.append((c.get("name") or name, _urdf_origin(c)[:3, 3],
                                     float(s.get("radius", "0"))))
        index[name] = len(links)
        links.append(link)
    if not links:
        raise InputError(f"{path.name}: a URDF without links")
    floating = set()
    for el in root.findall("joint"):
        name, kind = el.get("name", ""), el.get("type", "")
        parent, child = el.find("parent"), el.find("child")
        if parent is None or child is None or parent.get("link") not in index or child.get("link") not in index:
            raise InputError(f"joint {name}: its parent or child link is missing")
        c = links[index[child.get("link")]]
        if c.parent != -1:
            raise InputError(f"link {c.name}: the child of two joints")
        c.parent, c.origin = index[parent.get("link")], _urdf_origin(el)
        axis_el = el.find("axis")
        axis = np.array(_numbers(axis_el.get("xyz", "1 0 0"), f"joint {name} axis", 3)) if axis_el is not None \
            else np.array([1.0, 0.0, 0.0])
        limit = el.find("limit")
        lim = (lambda k: float(limit.get(k)) if limit is not None and limit.get(k) is not None else None)
        if kind in ("revolute", "continuous", "prismatic"):
            if not np.linalg.norm(axis) > 0:
                raise InputError(f"joint {name}: axis must not be zero")
            lower, upper = (lim("lower"), lim("upper")) if kind != "continuous" else (None, None)
            effort, velocity = lim("effort"), lim("velocity")
            c.joints.append(_Joint(name=name, kind="prismatic" if kind == "prismatic" else "revolute",
                                   anchor=np.zeros(3), axis=axis / np.linalg.norm(axis),
                                   lower=lower, upper=upper,
                                   torque=effort if effort and effort > 0 else None,
                                   speed=velocity if velocity and velocity > 0 else None,
                                   torque_source="<limit effort>"))
        elif kind in ("floating", "planar"):
            c.joints.append(_Joint(name=name, kind="free", anchor=np.zeros(3), axis=np.array([0, 0, 1.0])))
            floating.add(index[child.get("link")])
        elif kind != "fixed":
            raise InputError(f"joint {name}: unknown type {kind!r}")
    roots = [i for i, link in enumerate(links) if link.parent == -1]
    if len(roots) != 1:
        raise InputError(f"{path.name}: the links do not form one tree (roots: "
                         f"{', '.join(links[i].name for i in roots)})")
    base = roots[0]
    # a massless "world" root holding the robot by a floating (or fixed) joint: the base is its child
    while not links[base].has_inertial:
        kids = [i for i, link in enumerate(links) if link.parent == base]
        if len(kids) == 1 and (kids[0] in floating or not links[kids[0]].joints) and \
                (kids[0] in floating or links[base].name == "world"):
            base = kids[0]
        else:
            break
    links[base].joints = [j for j in links[base].joints if j.kind != "free"]
    return _Tree(fmt="URDF", name=root.get("name", path.stem), links=links, base=base)


# MJCF ---------------------------------------------------------------------------------

class _Compiler:
    def __init__(self, root: ET.Element):
        c = {}
        for el in root.iter("compiler"):
            c.update(el.attrib)
        self.degree = c.get("angle", "degree") == "degree"
        self.eulerseq = c.get("eulerseq", "xyz")
        self.autolimits = c.get("autolimits", "true") == "true"
        self.inertiafromgeom = c.get("inertiafromgeom", "auto")

    def angle(self, v: float) -> float:
        return math.radians(v) if self.degree else v


def _quat_matrix(w, x, y, z) -> np.ndarray:
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n == 0:
        raise InputError("quat: must not be zero")
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _mj_rotation(a: dict, comp: _Compiler, what: str) -> np.ndarray:
    if "quat" in a:
        return _quat_matrix(*_numbers(a["quat"], f"{what} quat", 4))
    if "axisangle" in a:
        x, y, z, ang = _numbers(a["axisangle"], f"{what} axisangle", 4)
        return _rot_axis((x, y, z), comp.angle(ang))
    if "euler" in a:
        angles = _numbers(a["euler"], f"{what} euler", 3)
        R = np.eye(3)
        for ch, ang in zip(comp.eulerseq, angles):
            Ra = _rot_axis({"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}[ch.lower()], comp.angle(ang))
            R = R @ Ra if ch.islower() else Ra @ R  # lower case: axes that turn with the frame
        return R
    if "xyaxes" in a:
        v = np.array(_numbers(a["xyaxes"], f"{what} xyaxes", 6))
        x = v[:3] / np.linalg.norm(v[:3])
        y = v[3:] - (v[3:] @ x) * x
        y /= np.linalg.norm(y)
        return np.column_stack([x, y, np.cross(x, y)])
    if "zaxis" in a:
        z = np.array(_numbers(a["zaxis"], f"{what} zaxis", 3))
        z /= np.linalg.norm(z)
        c = np.cross([0.0, 0.0, 1.0], z)
        if np.linalg.norm(c) < 1e-12:
            return np.eye(3) if z[2] > 0 else _rot_axis((1, 0, 0), math.pi)
        return _rot_axis(c, math.atan2(np.linalg.norm(c), z[2]))
    return np.eye(3)


def _mj_pose(a: dict, comp: _Compiler, what: str) -> np.ndarray:
    return _transform(_mj_rotation(a, comp, what), _numbers(a.get("pos", "0 0 0"), f"{what} pos", 3))


def _inline_includes(root: ET.Element, folder: Path, depth: int = 0) -> None:
    for parent in list(root.iter()):
        for i, child in enumerate(list(parent)):
            if child.tag == "include":
                if depth > 8:
                    raise InputError("include: nested too deeply")
                sub = folder / child.get("file", "")
                inc = _parse_xml(sub)
                _inline_includes(inc, sub.parent, depth + 1)
                parent.remove(child)
                kids = list(inc) if inc.tag == "mujoco" else [inc]
                for k, el in enumerate(kids):
                    parent.insert(i + k, el)


def _mj_defaults(root: ET.Element) -> dict:
    """class -> tag -> attributes, each class holding its parents' too."""
    out: dict = {}

    def walk(el, name, inherited):
        mine = {tag: dict(attrs) for tag, attrs in inherited.items()}
        for child in el:
            if child.tag != "default":
                tag = "actuator" if child.tag in ACTUATOR_TAGS else child.tag
                mine.setdefault(tag, {}).update(child.attrib)
        out[name] = mine
        for child in el:
            if child.tag == "default":
                walk(child, child.get("class", "main"), mine)

    for el in root.findall("default"):
        walk(el, el.get("class", "main"), {})
    out.setdefault("main", {})
    return out


def _read_mjcf(root: ET.Element, path: Path) -> _Tree:
    _inline_includes(root, path.parent)
    comp = _Compiler(root)
    if comp.inertiafromgeom == "true":
        raise InputError(f"{path.name}: compiler inertiafromgeom=\"true\" takes every body's inertia from its "
                         "geoms, which the importer does not compute; give each body an <inertial>")
    defaults = _mj_defaults(root)

    def attrs(el, cls: str | None) -> dict:
        name = el.get("class") or cls or "main"
        if name not in defaults:
            raise InputError(f"{el.tag} {el.get('name', '')}: unknown class {name!r}")
        out = dict(defaults[name].get(el.tag, {}))
        out.update({k: v for k, v in el.attrib.items() if k != "class"})
        return out

    world = root.find("worldbody")
    if world is None:
        raise InputError(f"{path.name}: an MJCF without <worldbody>")
    links: list[_Link] = []
    nq = [0]

    def add_elements(link: _Link, el, T: np.ndarray, cls):
        for child in el:
            if child.tag == "frame":
                a = attrs(child, cls)
                add_elements(link, child, T @ _mj_pose(a, comp, "frame"), child.get("childclass") or cls)
            elif child.tag == "geom":
                a = attrs(child, cls)
                kind = a.get("type", "mesh" if "mesh" in a else "sphere")
                if kind == "sphere":
                    centre = (T @ np.r_[_numbers(a.get("pos", "0 0 0"), "geom pos", 3), 1.0])[:3]
                    link.spheres.append((a.get("name", ""), centre, _numbers(a.get("size", "0"), "geom size")[0]))
                if float(a.get("mass", "1")) != 0 and float(a.get("density", "1")) != 0:
                    link.geoms_without_inertial = True
            elif child.tag == "site":
                a = attrs(child, cls)
                centre = (T @ np.r_[_numbers(a.get("pos", "0 0 0"), "site pos", 3), 1.0])[:3]
                link.sites.append((a.get("name", ""), centre))

    def body(el, parent: int, T_parent: np.ndarray, cls):
        name = el.get("name", f"body{len(links)}")
        cls = el.get("childclass") or cls
        link = _Link(name=name, parent=parent, origin=T_parent @ _mj_pose(el.attrib, comp, f"body {name}"))
        i = len(links)
        links.append(link)
        for child in el:
            if child.tag == "freejoint":
                link.joints.append(_Joint(name=child.get("name", ""), kind="free", anchor=np.zeros(3),
                                          axis=np.array([0, 0, 1.0]), qposadr=nq[0]))
                nq[0] += 7
            elif child.tag == "joint":
                a = attrs(child, cls)
                kind = a.get("type", "hinge")
                jname = a.get("name", f"{name}_joint{len(link.joints)}")
                j = _Joint(name=jname, kind={"hinge": "revolute", "slide": "prismatic"}.get(kind, kind),
                           anchor=np.array(_numbers(a.get("pos", "0 0 0"), f"joint {jname} pos", 3)),
                           axis=np.array(_numbers(a.get("axis", "0 0 1"), f"joint {jname} axis", 3)),
                           qposadr=nq[0])
                nq[0] += {"free": 7, "ball": 4}.get(kind, 1)
                scale = comp.angle if kind == "hinge" else (lambda v: v)
                j.ref = scale(float(a.get("ref", "0")))
                limited = a.get("limited", "auto")
                if "range" in a and (limited == "true" or (limited == "auto" and comp.autolimits)):
                    j.lower, j.upper = (scale(v) for v in _numbers(a["range"], f"joint {jname} range", 2))
                if "actuatorfrcrange" in a and a.get("actuatorfrclimited", "auto") != "false":
                    j.torque = max(abs(v) for v in _numbers(a["actuatorfrcrange"], f"joint {jname} actuatorfrcrange", 2))
                    j.torque_source = "actuatorfrcrange"
                link.joints.append(j)
            elif child.tag == "inertial":
                a = child.attrib
                T = _mj_pose(a, comp, f"body {name} inertial")
                mass = float(a.get("mass", "0"))
                if "fullinertia" in a:
                    xx, yy, zz, xy, xz, yz = _numbers(a["fullinertia"], f"body {name} fullinertia", 6)
                    I = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
                else:
                    I = np.diag(_numbers(a.get("diaginertia", "0 0 0"), f"body {name} diaginertia", 3))
                _check_inertia(name, mass, I, "body")
                R = T[:3, :3]
                link.mass, link.com, link.inertia, link.has_inertial = mass, T[:3, 3], R @ I @ R.T, True
        add_elements(link, el, np.eye(4), cls)

        def kids(container, T):
            for child in container:
                if child.tag == "body":
                    body(child, i, T, cls)
                elif child.tag == "frame":
                    kids(child, T @ _mj_pose(attrs(child, cls), comp, "frame"))
        kids(el, np.eye(4))

    tops = []

    def top(container, T, cls):
        for child in container:
            if child.tag == "body":
                tops.append(len(links))
                body(child, -1, T, cls)
            elif child.tag == "frame":
                top(child, T @ _mj_pose(child.attrib, comp, "frame"), child.get("childclass") or cls)
    top(world, np.eye(4), None)
    if not tops:
        raise InputError(f"{path.name}: no body in <worldbody>")
    free = [i for i in tops if any(j.kind == "free" for j in links[i].joints)]
    base = free[0] if free else max(tops, key=lambda i: len(_subtree(_Tree("", "", links, i), i)))
    for link in links:
        if link.geoms_without_inertial and not link.has_inertial and comp.inertiafromgeom != "false":
            raise InputError(f"body {link.name}: no <inertial> (its inertia would come from its geoms, "
                             "which the importer does not compute); give it an <inertial>")
    # actuators' torque limits
    actuator = root.find("actuator")
    comp_lim = comp.autolimits
    if actuator is not None:
        for el in actuator:
            cls = el.get("class") or "main"
            if cls not in defaults:
                raise InputError(f"actuator {el.get('name', '')}: unknown class {cls!r}")
            a = dict(defaults[cls].get("actuator", {}))
            a.update(el.attrib)
            target = a.get("joint")
            if not target:
                continue
            best = None
            if "forcerange" in a and (a.get("forcelimited") == "true" or (a.get("forcelimited", "auto") == "auto" and comp_lim)):
                best = max(abs(v) for v in _numbers(a["forcerange"], f"actuator {a.get('name', '')} forcerange", 2))
            elif el.tag == "motor" or (el.tag == "general" and a.get("biastype", "none") == "none"):
                if "ctrlrange" in a and (a.get("ctrllimited") == "true" or (a.get("ctrllimited", "auto") == "auto" and comp_lim)):
                    gear = abs(_numbers(a.get("gear", "1"), "actuator gear")[0])
                    best = max(abs(v) for v in _numbers(a["ctrlrange"], "actuator ctrlrange", 2)) * gear
            if best is None:
                continue
            for link in links:
                for j in link.joints:
                    if j.name == target:
                        j.torque = best if j.torque is None or j.torque_source != "actuatorfrcrange" else min(j.torque, best)
                        j.torque_source = j.torque_source or f"actuator {a.get('name', el.tag)}"
    keyframes = {}
    for k, el in enumerate(root.findall("keyframe/key")):
        if "qpos" in el.attrib:
            keyframes[el.get("name", f"key{k}")] = np.array(_numbers(el.get("qpos"), f"keyframe {el.get('name', k)} qpos"))
    model = root.get("model", path.stem)
    links[base].joints = [j for j in links[base].joints if j.kind != "free"]
    tree = _Tree(fmt="MJCF", name=model, links=links, base=base, keyframes=keyframes, nq=nq[0])
    for name, qpos in keyframes.items():
        if len(qpos) != tree.nq:
            raise InputError(f"keyframe {name}: qpos has {len(qpos)} values, the model has {tree.nq}")
    return tree


def read_tree(path) -> _Tree:
    """The kinematic tree of a URDF or MJCF file; ``InputError`` for a file of neither kind."""
    path = Path(path)
    root = _parse_xml(path)
    if root.tag == "robot":
        return _read_urdf(root, path)
    if root.tag == "mujoco":
        return _read_mjcf(root, path)
    raise InputError(f"{path.name}: neither URDF (<robot>) nor MJCF (<mujoco>): its root is <{root.tag}>")


# --------------------------------------------------------------------------------------
# The legs.

@dataclass
class _Foot:
    link: int
    point: np.ndarray  # in the link's frame
    radius: float
    label: str


@dataclass
class _FoundLeg:
    joints: list  # [(link index, joint index in the link)] × 3, base to foot
    foot: _Foot


def _revolute_path(tree: _Tree, link: int) -> list | None:
    """The moving joints from the base to ``link`` [(link, k)], or None outside the base's subtree."""
    out = []
    i = link
    while i != tree.base:
        if i == -1:
            return None
        out[:0] = [(i, k) for k in range(len(tree.links[i].joints))]
        i = tree.links[i].parent
    return out


def _rigid_group(tree: _Tree, head: int) -> list[int]:
    """``head`` and the links welded to it (no joint between)."""
    out, stack = [], [head]
    while stack:
        i = stack.pop()
        out.append(i)
        stack.extend(k for k in tree.children(i) if not tree.links[k].joints)
    return out


def _find_foot(tree: _Tree, head: int, knee: np.ndarray, frames: dict) -> _Foot | None:
    group = _rigid_group(tree, head)

    def world(i, p):
        return (frames[i] @ np.r_[p, 1.0])[:3]

    named_spheres = [(i, s) for i in group for s in tree.links[i].spheres if FOOT_WORD.search(s[0] or "")]
    if named_spheres:
        i, (name, centre, r) = named_spheres[0]
        return _Foot(i, centre, r, f"geom {name}" if tree.fmt == "MJCF" else f"link {tree.links[i].name}")
    named_sites = [(i, s) for i in group for s in tree.links[i].sites if FOOT_WORD.search(s[0] or "")]
    if named_sites:
        i, (name, centre) = named_sites[0]
        return _Foot(i, centre, _sphere_at(tree.links[i], centre), f"site {name}")
    named_links = [i for i in group if FOOT_WORD.search(tree.links[i].name)]
    if named_links:
        return _link_foot(tree, named_links[0], knee, frames)
    spheres = [(i, s) for i in group for s in tree.links[i].spheres]
    if spheres:
        i, (name, centre, r) = max(spheres, key=lambda t: np.linalg.norm(world(t[0], t[1][1]) - knee))
        return _Foot(i, centre, r, f"geom {name}" if tree.fmt == "MJCF" else f"link {tree.links[i].name}")
    deepest = [i for i in group if i != head and not tree.children(i)]
    if deepest:
        i = max(deepest, key=lambda k: np.linalg.norm(frames[k][:3, 3] - knee))
        return _link_foot(tree, i, knee, frames)
    return None


def _sphere_at(link: _Link, centre: np.ndarray) -> float:
    for _, c, r in link.spheres:
        if np.linalg.norm(np.asarray(c) - centre) < 1e-3:
            return float(r)
    return 0.0


def _link_foot(tree: _Tree, i: int, knee, frames) -> _Foot:
    """A link as the foot: its sphere (the farthest from the knee) when it has one, else its origin."""
    link = tree.links[i]
    kind = "link" if tree.fmt == "URDF" else "body"
    if link.spheres:
        name, centre, r = max(link.spheres, key=lambda s: np.linalg.norm((frames[i] @ np.r_[s[1], 1.0])[:3] - knee))
        return _Foot(i, np.asarray(centre, dtype=float), float(r), f"{kind} {link.name}")
    return _Foot(i, np.zeros(3), 0.0, f"{kind} {link.name}")


def _named_foot(tree: _Tree, name: str, frames: dict) -> _Foot | None:
    for i, link in enumerate(tree.links):
        for s in link.spheres:
            if s[0] == name and tree.fmt == "MJCF":
                return _Foot(i, np.asarray(s[1], dtype=float), float(s[2]), f"geom {name}")
        for s in link.sites:
            if s[0] == name:
                return _Foot(i, np.asarray(s[1], dtype=float), _sphere_at(link, np.asarray(s[1])), f"site {name}")
    for i, link in enumerate(tree.links):
        if link.name == name:
            knee = frames.get(link.parent, np.eye(4))[:3, 3] if i in frames else np.zeros(3)
            return _link_foot(tree, i, knee, frames)
    return None


def _all_names(tree: _Tree) -> list[str]:
    out = [link.name for link in tree.links]
    for link in tree.links:
        out += [s[0] for s in link.spheres if s[0]] + [s[0] for s in link.sites if s[0]]
    return out


def find_legs(tree: _Tree, feet: list[str] | None = None) -> list[_FoundLeg]:
    """The legs: each three revolute joints from the base to its foot (the feet named, or found)."""
    frames = _frames(tree, {})
    if feet is not None:
        legs = []
        for ours, name in zip(LEGS, feet):
            foot = _named_foot(tree, name, frames)
            if foot is None:
                near = difflib.get_close_matches(name, _all_names(tree), n=1)
                raise InputError(f"--feet {ours}: no link, site or geom named {name!r}"
                                 + (f" (did you mean {near[0]}?)" if near else ""))
            path = _revolute_path(tree, foot.link)
            if path is None:
                raise InputError(f"--feet {ours}: {name!r} does not hang from the base {tree.links[tree.base].name}")
            kinds = [tree.links[i].joints[k].kind for i, k in path]
            if len(path) != 3 or set(kinds) != {"revolute"}:
                raise InputError(f"--feet {ours}: {name!r} hangs from {len(path)} moving joints "
                                 f"({', '.join(tree.links[i].joints[k].name for i, k in path) or 'none'}), "
                                 "a leg has 3 revolute ones")
            legs.append(_FoundLeg(path, foot))
        return legs
    legs = []
    base_group = set(_rigid_group(tree, tree.base))
    for start in _subtree(tree, tree.base):
        link = tree.links[start]
        if not link.joints or link.parent not in base_group:
            continue
        sub = _subtree(tree, start)
        moving = [i for i in sub if tree.links[i].joints]
        joints = [(i, k) for i in moving for k in range(len(tree.links[i].joints))]
        if len(joints) != 3 or any(tree.links[i].joints[k].kind != "revolute" for i, k in joints):
            continue
        last = joints[-1][0]
        path = _revolute_path(tree, last)
        if [p for p in path if p[0] in sub] != joints:  # not one chain
            continue
        knee_world = (_joint_frame(tree, frames, last, joints[-1][1], {}) @ np.r_[tree.links[last].joints[-1].anchor, 1.0])[:3]
        foot = _find_foot(tree, last, knee_world, frames)
        if foot is None:
            raise InputError(f"the chain of joints {', '.join(tree.links[i].joints[k].name for i, k in joints)} "
                             "ends without a foot (no link, site or geom named like foot, no sphere, no link "
                             "below the knee); name the feet with --feet LF,LH,RF,RH")
        legs.append(_FoundLeg(joints, foot))
    if len(legs) != 4:
        found = "; ".join(", ".join(tree.links[i].joints[k].name for i, k in g.joints) for g in legs)
        raise InputError(f"not a quadruped: found {len(legs)} legs (chains of 3 revolute joints from the base "
                         f"{tree.links[tree.base].name} to a foot)" + (f": {found}" if found else "")
                         + "; name the feet with --feet LF,LH,RF,RH if the file has four")
    return legs


def _check_masses(tree: _Tree) -> None:
    """A rigid group of links (joined by fixed joints) that carries moving links must have mass."""
    for head in _subtree(tree, tree.base):
        if head != tree.base and not tree.links[head].joints:
            continue
        group = _rigid_group(tree, head)
        carries = any(tree.links[k].joints for i in group for k in tree.children(i))
        if carries and sum(tree.links[i].mass for i in group) <= 0:
            link = tree.links[head]
            what = "link" if tree.fmt == "URDF" else "body"
            has = "an <inertial> of mass 0" if link.has_inertial else "no <inertial>"
            raise InputError(f"{what} {link.name} has children and {has}, nor anything fixed to it with mass "
                             "(mass 0 suits only a massless frame); give it its <inertial>")


def _leg_label(tree: _Tree, name: str) -> str | None:
    """Our leg name in a maker's joint or link name (``FL_hip_joint`` → LF), else None."""
    tokens = re.split(r"[^A-Za-z0-9]+", name)
    for n in (2, 1):
        for k in range(len(tokens) - n + 1):
            t = "_".join(tokens[k:k + n])
            for cand in (t, t.upper(), t.lower()):
                if cand in MAKER_LEG_NAMES:
                    return cand
    return None


def _classify(hips: np.ndarray) -> list[str]:
    c = hips.mean(axis=0)
    names = [("L" if h[1] > c[1] else "R") + ("F" if h[0] > c[0] else "H") for h in hips]
    if sorted(names) != sorted(LEGS):
        raise InputError("cannot tell the legs apart: their hips lie at "
                         + "; ".join(f"({h[0]:.3f}, {h[1]:.3f}, {h[2]:.3f})" for h in hips)
                         + " m, not one in each quarter (front/hind × left/right)")
    return names


@dataclass
class ImportedRobot:
    """The robot and what the importer found: each leg's joints (maker's names) and foot."""

    robot: Robot
    legs: dict  # ours -> (joint names, foot label)
    pose_from: str


def _parse_number(v, what):
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    try:
        return float(v)
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected a number, got {v!r}") from None


def import_robot(path, *, feet: list[str] | None = None, pose: dict | None = None, name: str | None = None,
                 robot_id: str | None = None, keyframe: str | None = None, licence: str = "",
                 notes: str = "") -> ImportedRobot:
    """The robot of a URDF or MJCF file (see the module's docstring); ``feet`` the foot names in
    our order LF, LH, RF, RH; ``pose`` maker's joint name -> value (rad, or m for a slider);
    ``keyframe`` an MJCF keyframe's name (default: one named like home or stand, else the first)."""
    path = Path(path)
    tree = read_tree(path)
    if feet is not None and len(feet) != 4:
        raise InputError(f"--feet: expected 4 names (LF,LH,RF,RH), got {len(feet)}")
    _check_masses(tree)
    found = find_legs(tree, feet)
    zero = {}
    frames0 = _frames(tree, zero)

    def anchor_axis(frames, q, i, k):
        T = _joint_frame(tree, frames, i, k, q)
        j = tree.links[i].joints[k]
        return (T @ np.r_[j.anchor, 1.0])[:3], T[:3, :3] @ j.axis

    def foot_centre(frames, g):
        return (frames[g.foot.link] @ np.r_[g.foot.point, 1.0])[:3]

    hips0 = np.array([anchor_axis(frames0, zero, *g.joints[0])[0] for g in found])
    names = list(LEGS) if feet is not None else _classify(hips0)
    if feet is not None:
        guess = [("L" if h[1] > hips0[:, 1].mean() else "R") + ("F" if h[0] > hips0[:, 0].mean() else "H")
                 for h in hips0]
        for ours, g, h in zip(names, guess, hips0):
            if g != ours:
                raise InputError(f"--feet: the {ours} foot's hip lies at ({h[0]:.3f}, {h[1]:.3f}, {h[2]:.3f}) m, "
                                 f"where a {g} hip is; give the feet in the order LF,LH,RF,RH")
    # the geometry at the maker's zero pose
    geometry = {}
    for ours, g in zip(names, found):
        jn = [tree.links[i].joints[k].name for i, k in g.joints]
        anchors, axes = zip(*(anchor_axis(frames0, zero, i, k) for i, k in g.joints))
        for jname, a, e, word in zip(jn, axes, (0, 1, 1), ("hip abduction about x", "hip flexion about y",
                                                         "knee about y")):
            if 1.0 - abs(a[e]) > AXIS_TOL:
                raise InputError(f"leg {ours}: joint {jname} turns about ({a[0]:.3f}, {a[1]:.3f}, {a[2]:.3f}) in the "
                                 f"base frame at the zero pose; a leg here is {word} (then hip flexion and knee about y)")
        signs = [float(np.sign(axes[0][0])), float(np.sign(axes[1][1])), float(np.sign(axes[2][1]))]
        hip, hfe, kfe = anchors
        foot = foot_centre(frames0, g)
        t, s = (kfe - hfe)[[0, 2]], (foot - kfe)[[0, 2]]
        if np.linalg.norm(s) < 1e-3:
            raise InputError(f"leg {ours}: its foot ({g.foot.label}) lies on the knee joint {jn[2]}; name the feet with --feet")
        q2_0 = float(np.arctan2(-t[0], -t[1]))
        q3_0 = float(np.arctan2(-s[0], -s[1])) - q2_0
        q3_0 = (q3_0 + np.pi) % (2 * np.pi) - np.pi
        lateral = SIDE[ours] * float(foot[1] - hip[1])
        if lateral < 0:
            raise InputError(f"leg {ours}: its foot lies {abs(lateral):.3f} m inwards of its hip at the zero pose; "
                             "the leg model needs it outwards (or level)")
        geometry[ours] = dict(joints=jn, signs=signs, offsets=[0.0, q2_0 + 0.0, q3_0 + 0.0],
                              hfe_offset=(float(hfe[0] - hip[0]), float(hfe[2] - hip[2])),
                              abduction=lateral, thigh=float(np.linalg.norm(t)), shank=float(np.linalg.norm(s)),
                              found=g)

    def joint_range(ours, k):
        j = tree.joint(geometry[ours]["joints"][k])
        lo, hi = (j.lower, j.upper) if j.lower is not None and j.upper is not None else (-math.pi, math.pi)
        sg, off = geometry[ours]["signs"][k], geometry[ours]["offsets"][k]
        return tuple(sorted((sg * lo + off, sg * hi + off)))

    # the standing pose
    q: dict[str, float] = {}
    pose_from = ""
    if tree.keyframes and (keyframe is not None or not pose):
        if keyframe is None:
            keyframe = next((n for w in KEYFRAME_WORDS for n in tree.keyframes if n.lower().startswith(w)),
                            next(iter(tree.keyframes)))
        if keyframe not in tree.keyframes:
            raise InputError(f"--keyframe: no keyframe {keyframe!r} (known: {', '.join(tree.keyframes)})")
        qpos = tree.keyframes[keyframe]
        for link in tree.links:
            for j in link.joints:
                if j.kind in ("revolute", "prismatic"):
                    q[j.name] = float(qpos[j.qposadr])
        pose_from = f"keyframe {keyframe}"
    elif keyframe is not None:
        raise InputError("--keyframe: the file has no keyframes")
    if pose:
        known = tree.joint_names()
        for jname, v in pose.items():
            if jname not in known:
                near = difflib.get_close_matches(jname, known, n=1)
                raise InputError(f"--pose: unknown joint {jname!r}" + (f" (did you mean {near[0]}?)" if near else
                                                                        f" (joints: {', '.join(known)})"))
            q[jname] = _parse_number(v, f"--pose {jname}")
        pose_from = (pose_from + " with " if pose_from else "") + "the joint values given"
    if not pose_from:
        for ours in names:
            g = geometry[ours]
            if abs(math.sin(g["offsets"][2])) >= math.sin(BENT):
                q3 = g["offsets"][2]
            else:
                lo, hi = joint_range(ours, 2)
                if lo < 0 < hi or abs(math.sin(0.5 * (lo + hi))) < math.sin(BENT):
                    raise InputError(f"no standing pose: the file has no keyframe and leg {ours}'s knee "
                                     f"{g['joints'][2]} is straight at the zero pose with a range on both sides "
                                     "of straight; give the pose with --pose JOINT=VALUE,…")
                q3 = 0.5 * (lo + hi)
            l1, l2, ox = g["thigh"], g["shank"], g["hfe_offset"][0]
            A, B = l1 + l2 * math.cos(q3), l2 * math.sin(q3)
            R = math.hypot(A, B)
            phi = math.atan2(B, A)
            q2 = math.asin(max(-1.0, min(1.0, ox / R))) - phi  # the foot below the hip
            ours_q = (0.0, q2, q3)
            for k, jname in enumerate(g["joints"]):
                q[jname] = (ours_q[k] - g["offsets"][k]) / g["signs"][k]
        pose_from = "the default rule (knees as at the zero pose or mid-range, feet below the hips)"
    # the standing pose: mass, CoM, inertia
    frames = _frames(tree, q)
    ids = _subtree(tree, tree.base)
    mass = float(sum(tree.links[i].mass for i in ids))
    if not mass > 0:
        raise InputError(f"{path.name}: no link has mass")
    coms = {i: (frames[i] @ np.r_[tree.links[i].com, 1.0])[:3] for i in ids}
    com = sum(tree.links[i].mass * coms[i] for i in ids) / mass
    inertia = np.zeros((3, 3))
    for i in ids:
        R, r, m = frames[i][:3, :3], coms[i] - com, tree.links[i].mass
        inertia += R @ tree.links[i].inertia @ R.T + m * (r @ r * np.eye(3) - np.outer(r, r))
    legs, contacts, pose_record, report = [], [], {}, {}
    for ours in LEGS:
        g = geometry[ours]
        fl = g["found"]
        hip, _ = anchor_axis(frames, q, *fl.joints[0])
        centre = foot_centre(frames, fl)
        radius = fl.foot.radius
        contact = centre - np.array([0.0, 0.0, radius]) - com
        contacts.append(float(contact[2]))
        q_maker = [q.get(n, 0.0) for n in g["joints"]]
        pose_record.update(dict(zip(g["joints"], q_maker)))
        q_ours = np.array([g["signs"][k] * q_maker[k] + g["offsets"][k] for k in range(3)])
        joints = []
        for k, jname in enumerate(g["joints"]):
            j = tree.joint(jname)
            if j.torque is None:
                where = "<limit effort>" if tree.fmt == "URDF" else "an actuator or actuatorfrcrange"
                raise InputError(f"joint {jname}: no torque limit ({where}); the robot file needs one per joint")
            lo, hi = joint_range(ours, k)
            joints.append(Joint(lower=lo, upper=hi, torque=float(j.torque), speed=j.speed, maker_name=jname,
                                sign=g["signs"][k], offset=g["offsets"][k]))
        if abs(math.sin(q_ours[2])) < STRETCH_TOL:
            raise InputError(f"leg {ours}: the knee {g['joints'][2]} is straight at the standing pose "
                             f"({pose_from}); give a pose with bent knees with --pose")
        maker = _leg_label(tree, g["joints"][0]) or g["joints"][0]
        leg = Leg(name=ours, hip=tuple(float(v) for v in hip - com), foot=tuple(float(v) for v in contact),
                  hfe_offset=g["hfe_offset"], abduction_offset=g["abduction"], thigh=g["thigh"], shank=g["shank"],
                  knee="backward" if math.sin(q_ours[2]) < 0 else "forward", foot_radius=float(radius),
                  joints=tuple(joints), maker_name=maker)
        mine = foot_position(leg, q_ours)
        if np.abs(mine - (centre - hip)).max() > FIT_TOL:
            raise InputError(f"leg {ours} ({', '.join(g['joints'])}) does not fit the 3-joint leg model: its foot "
                             f"lies {np.abs(mine - (centre - hip)).max() * 1000:.1f} mm from the model's at the standing pose")
        legs.append(leg)
        report[ours] = (g["joints"], fl.foot.label)
    if max(contacts) >= 0:
        raise InputError(f"the feet are not below the CoM at the standing pose ({pose_from})")
    spread = max(contacts) - min(contacts)
    stand_height = -min(contacts)
    I = inertia
    robot = Robot(id=robot_id or path.stem, name=name or tree.name, mass=mass,
                  inertia=tuple(float(v) for v in (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])),
                  stand_height=float(stand_height), legs=tuple(legs),
                  source={"model": tree.name, "file": path.name, "licence": licence,
                          "pose": {"keyframe": keyframe or "", "joints": pose_record},
                          "notes": (notes + " " if notes else "") + f"Imported from the {tree.fmt} file; standing pose "
                                   f"from {pose_from}; the feet's heights differ by {spread * 1000:.1f} mm, "
                                   "stand_height is the CoM's height over the lowest contact."})
    try:
        robot = robot_from_dict(robot_to_dict(robot))
    except InputError as e:
        raise InputError(f"the imported robot is not valid: {e}") from None
    return ImportedRobot(robot=robot, legs=report, pose_from=pose_from)
