"""A URDF parsed into a kinematic tree in numpy, independent of PyBullet.

What the design tools need without a physics engine: link masses, centres of mass and inertias,
joint origins, axes and limits, forward kinematics of any link or point, leg chains, and the
geometric Jacobian of a point. Units are those of the file (for SimRoach2: cm, g, g·cm²; see
:mod:`sns_compiler.body.units`).

Conventions follow URDF: a joint's origin places the child link frame in the parent link frame
at q = 0; revolute joints rotate the child frame about ``axis`` (expressed in the child/joint
frame) by q. Errors in the file are :class:`sns_compiler.errors.SNSError` with file:line:col.
"""

from __future__ import annotations

import math
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import Loc, SNSError, did_you_mean

MOVABLE = ("revolute", "continuous", "prismatic", "spherical")
"""Joint types that have a joint variable (an entry in joint-angle vectors)."""
KNOWN_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical")
"""Every joint type URDF defines; any other is refused."""


@dataclass
class _Elem:
    tag: str
    attrib: dict[str, str]
    loc: Loc
    children: list[_Elem] = field(default_factory=list)

    def find(self, tag: str) -> _Elem | None:
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list[_Elem]:
        return [c for c in self.children if c.tag == tag]


def _parse_xml(text: str, file: str) -> _Elem:
    parser = xml.parsers.expat.ParserCreate()
    stack: list[_Elem] = []
    root: list[_Elem] = []

    def start(tag, attrib):
        e = _Elem(tag, dict(attrib), Loc(file, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1))
        if stack:
            stack[-1].children.append(e)
        else:
            root.append(e)
        stack.append(e)

    def end(tag):
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(text, True)
    except xml.parsers.expat.ExpatError as exc:
        raise SNSError.at(
            Loc(file, exc.lineno, exc.offset + 1),
            f"XML syntax error: {xml.parsers.expat.ErrorString(exc.code)}",
            "well-formed URDF XML",
        ) from None
    if not root:
        raise SNSError.at(Loc(file, 1, 1), "empty XML document", "a <robot> element")
    return root[0]


def rotation_rpy(rpy) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rotation_axis_angle(axis, angle: float) -> np.ndarray:
    """Rodrigues rotation matrix about a unit ``axis``."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return np.array(
        [
            [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
            [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
            [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
        ]
    )


@dataclass
class Link:
    """One rigid link of the tree, in the units of the file.

    Attributes:
        name: the link's name.
        mass: its mass (0 when it has no ``<inertial>``).
        com: centre of mass in the link frame.
        inertia: 3x3 inertia tensor about the centre of mass, in the link frame.
        loc: where the ``<link>`` element is in the file.
        has_collision: whether it has a ``<collision>`` element.
    """

    name: str
    mass: float
    com: np.ndarray  # centre of mass in the link frame
    inertia: np.ndarray  # 3x3 about the COM, in the link frame
    loc: Loc
    has_collision: bool = False


@dataclass
class Joint:
    """One joint of the tree: it places its child link frame in its parent link frame.

    Attributes:
        name: the joint's name.
        type: its URDF type (one of ``KNOWN_TYPES``).
        parent: the parent link.
        child: the child link.
        xyz: origin of the child frame in the parent frame (at q = 0).
        rot: 3x3 rotation of the child frame in the parent frame (at q = 0).
        axis: unit axis of motion in the joint (child) frame.
        lower: lower limit (rad for a revolute joint; -inf when the joint has none).
        upper: upper limit (rad for a revolute joint; +inf when the joint has none).
        loc: where the ``<joint>`` element is in the file.
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: np.ndarray  # origin of the child frame in the parent frame
    rot: np.ndarray  # 3x3 rotation of the origin
    axis: np.ndarray  # unit axis in the joint frame
    lower: float
    upper: float
    loc: Loc

    @property
    def movable(self) -> bool:
        """True when the joint has a joint variable (its type is in ``MOVABLE``)."""
        return self.type in MOVABLE


@dataclass
class URDFModel:
    """A kinematic tree: links, joints in file order, and helpers for kinematics."""

    name: str
    file: str
    links: dict[str, Link]
    joints: dict[str, Joint]
    root: str

    # ---- structure ------------------------------------------------------------------------------
    @property
    def movable_joints(self) -> list[str]:
        """Names of the movable joints, in file order (the order of joint-angle vectors)."""
        return [j.name for j in self.joints.values() if j.movable]

    @property
    def total_mass(self) -> float:
        """Sum of the masses of all links (for SimRoach2: g)."""
        return float(sum(link.mass for link in self.links.values()))

    def joint(self, name: str, loc: Loc | None = None) -> Joint:
        """The joint called ``name``.

        Args:
            name: the joint's name in the URDF.
            loc: where the name was written, for the error.

        Raises:
            SNSError: no joint has that name (the message suggests the closest one).
        """
        try:
            return self.joints[name]
        except KeyError:
            raise SNSError.at(
                loc, f"unknown joint '{name}'{did_you_mean(name, self.joints)}", f"a joint of {self.file}"
            ) from None

    def link(self, name: str, loc: Loc | None = None) -> Link:
        """The link called ``name``.

        Args:
            name: the link's name in the URDF.
            loc: where the name was written, for the error.

        Raises:
            SNSError: no link has that name (the message suggests the closest one).
        """
        try:
            return self.links[name]
        except KeyError:
            raise SNSError.at(
                loc, f"unknown link '{name}'{did_you_mean(name, self.links)}", f"a link of {self.file}"
            ) from None

    def parent_joint(self, link: str) -> Joint | None:
        """The joint whose child is ``link``, or None for the root link (or an unknown name)."""
        return next((j for j in self.joints.values() if j.child == link), None)

    def chain(self, link: str) -> list[Joint]:
        """Joints from the root to ``link`` (root first)."""
        out: list[Joint] = []
        j = self.parent_joint(self.link(link).name)
        while j is not None:
            out.append(j)
            j = self.parent_joint(j.parent)
        return out[::-1]

    def subtree_links(self, link: str) -> list[str]:
        """``link`` and every link below it."""
        out = [link]
        for j in self.joints.values():
            if j.parent == link:
                out.extend(self.subtree_links(j.child))
        return out

    # ---- kinematics -------------------------------------------------------------------------------
    def _q(self, q) -> dict[str, float]:
        if q is None:
            return {}
        if isinstance(q, dict):
            return {k: float(v) for k, v in q.items()}
        names = self.movable_joints
        arr = np.asarray(q, dtype=float)
        if arr.shape != (len(names),):
            raise ValueError(f"expected {len(names)} joint angles, got shape {arr.shape}")
        return dict(zip(names, arr.tolist()))

    def link_frames(self, q=None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """(R, p) of every link frame in the root frame; ``q`` a dict by joint name or a vector
        over :attr:`movable_joints` (missing joints are 0)."""
        qd = self._q(q)
        frames = {self.root: (np.eye(3), np.zeros(3))}
        # joints in file order; parents may come later, so iterate until all placed
        pending = list(self.joints.values())
        while pending:
            rest = []
            for j in pending:
                if j.parent not in frames:
                    rest.append(j)
                    continue
                R, p = frames[j.parent]
                Rj = R @ j.rot
                pj = p + R @ j.xyz
                angle = qd.get(j.name, 0.0)
                if j.type in ("revolute", "continuous") and angle != 0.0:
                    Rj = Rj @ rotation_axis_angle(j.axis, angle)
                elif j.type == "prismatic" and angle != 0.0:
                    pj = pj + Rj @ (j.axis * angle)
                frames[j.child] = (Rj, pj)
            if len(rest) == len(pending):
                raise SNSError.at(rest[0].loc, "joint's parent link is not connected to the root", "a tree")
            pending = rest
        return frames

    def point(self, link: str, point=(0.0, 0.0, 0.0), q=None) -> np.ndarray:
        """Position in the root frame of ``point`` (link frame) on ``link``."""
        R, p = self.link_frames(q)[link]
        return p + R @ np.asarray(point, dtype=float)

    def joint_frame(self, joint: str, q=None) -> tuple[np.ndarray, np.ndarray]:
        """(origin, unit axis) of a joint in the root frame."""
        j = self.joint(joint)
        R, p = self.link_frames(q)[j.child]
        return p.copy(), R @ j.axis

    def jacobian(self, link: str, point=(0.0, 0.0, 0.0), q=None) -> tuple[list[str], np.ndarray]:
        """Linear-velocity Jacobian (3 x n) of a point on ``link`` over the revolute joints of its
        chain; returns (joint names, J)."""
        frames = self.link_frames(q)
        R, p = frames[link]
        x = p + R @ np.asarray(point, dtype=float)
        names, cols = [], []
        for j in self.chain(link):
            if j.type not in ("revolute", "continuous"):
                continue
            Rc, pc = frames[j.child]
            a = Rc @ j.axis
            names.append(j.name)
            cols.append(np.cross(a, x - pc))
        return names, (np.array(cols).T if cols else np.zeros((3, 0)))

    def com(self, q=None) -> np.ndarray:
        """Whole-body centre of mass in the root frame at joint angles ``q`` (a dict by joint
        name or a vector over ``movable_joints``; None: all 0), in the file's length unit."""
        frames = self.link_frames(q)
        acc = np.zeros(3)
        for name, link in self.links.items():
            R, p = frames[name]
            acc += link.mass * (p + R @ link.com)
        return acc / self.total_mass

    def subtree_inertia_about_axis(self, joint: str, q=None) -> float:
        """Moment of inertia of everything distal to ``joint``, held rigid, about its axis."""
        j = self.joint(joint)
        frames = self.link_frames(q)
        o, a = self.joint_frame(joint, q)
        total = 0.0
        for name in self.subtree_links(j.child):
            link = self.links[name]
            R, p = frames[name]
            c = p + R @ link.com
            inertia = R @ link.inertia @ R.T
            r = (c - o) - np.dot(c - o, a) * a
            total += float(a @ inertia @ a) + link.mass * float(r @ r)
        return total


# ---- parsing ------------------------------------------------------------------------------------
def _floats(e: _Elem, attr: str, n: int, default: str | None = None) -> np.ndarray:
    text = e.attrib.get(attr, default)
    if text is None:
        raise SNSError.at(e.loc, f"<{e.tag}> has no '{attr}' attribute", f'{attr}="..."')
    parts = text.split()
    try:
        vals = [float(x) for x in parts]
    except ValueError:
        raise SNSError.at(e.loc, f'<{e.tag}> {attr}="{text}" is not numeric', f"{n} numbers") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise SNSError.at(e.loc, f'<{e.tag}> {attr}="{text}" has {len(vals)} values', f"{n} finite numbers")
    return np.array(vals)


def _origin(e: _Elem | None) -> tuple[np.ndarray, np.ndarray]:
    if e is None:
        return np.zeros(3), np.eye(3)
    return _floats(e, "xyz", 3, "0 0 0"), rotation_rpy(_floats(e, "rpy", 3, "0 0 0"))


def load_urdf(path: str | Path) -> URDFModel:
    """Parse a URDF file (links, joints, inertials) into a :class:`URDFModel`.

    Raises:
        SNSError: the file cannot be read, or any problem ``parse_urdf`` reports.
    """
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SNSError.at(Loc(file), "file not found", "an existing URDF file") from None
    except OSError as exc:
        raise SNSError.at(Loc(file), f"cannot read file ({exc.strerror})", "a readable URDF file") from None
    return parse_urdf(text, file)


def parse_urdf(text: str, file: str = "<urdf>") -> URDFModel:
    """Parse URDF XML text into a kinematic tree.

    Reads every ``<link>`` (mass, centre of mass, inertia rotated into the link frame) and
    ``<joint>`` (type, parent, child, origin, unit axis, limits); values keep the file's units.

    Args:
        text: the XML.
        file: the name errors give for the text.

    Returns:
        The model, its links connected into one tree.

    Raises:
        SNSError: at the element's line and column, for malformed XML, a root element other than
            ``<robot>``, a missing or duplicate name, a negative mass, an unknown joint type or
            link, a link with two parents, a zero axis, a revolute joint without ``<limit>`` or
            with lower > upper, or not exactly one root link.
    """
    robot = _parse_xml(text, file)
    if robot.tag != "robot":
        raise SNSError.at(robot.loc, f"root element is <{robot.tag}>", "<robot>")
    links: dict[str, Link] = {}
    for e in robot.findall("link"):
        name = e.attrib.get("name")
        if not name:
            raise SNSError.at(e.loc, "<link> has no name", 'name="..."')
        if name in links:
            raise SNSError.at(
                e.loc, f"duplicate link '{name}' (first at {links[name].loc})", "unique link names"
            )
        inertial = e.find("inertial")
        mass, com, inertia = 0.0, np.zeros(3), np.zeros((3, 3))
        if inertial is not None:
            m = inertial.find("mass")
            if m is None:
                raise SNSError.at(inertial.loc, "<inertial> has no <mass>", "<mass value=.../>")
            mass = float(_floats(m, "value", 1)[0])
            if mass < 0:
                raise SNSError.at(m.loc, f"negative mass {mass}", "a mass >= 0")
            com, Rc = _origin(inertial.find("origin"))
            ie = inertial.find("inertia")
            if ie is not None:
                v = {k: float(_floats(ie, k, 1, "0")[0]) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
                inertia = np.array(
                    [
                        [v["ixx"], v["ixy"], v["ixz"]],
                        [v["ixy"], v["iyy"], v["iyz"]],
                        [v["ixz"], v["iyz"], v["izz"]],
                    ]
                )
                inertia = Rc @ inertia @ Rc.T
        links[name] = Link(name, mass, com, inertia, e.loc, e.find("collision") is not None)
    joints: dict[str, Joint] = {}
    children: set[str] = set()
    for e in robot.findall("joint"):
        name = e.attrib.get("name")
        if not name:
            raise SNSError.at(e.loc, "<joint> has no name", 'name="..."')
        if name in joints:
            raise SNSError.at(
                e.loc, f"duplicate joint '{name}' (first at {joints[name].loc})", "unique joint names"
            )
        jtype = e.attrib.get("type", "")
        if jtype not in KNOWN_TYPES:
            raise SNSError.at(
                e.loc,
                f"joint '{name}' has type '{jtype}'{did_you_mean(jtype, KNOWN_TYPES)}",
                ", ".join(KNOWN_TYPES),
            )
        ends = {}
        for tag in ("parent", "child"):
            sub = e.find(tag)
            if sub is None or "link" not in sub.attrib:
                raise SNSError.at(e.loc, f"joint '{name}' has no <{tag} link=...>", f'<{tag} link="..."/>')
            lname = sub.attrib["link"]
            if lname not in links:
                raise SNSError.at(
                    sub.loc,
                    f"joint '{name}': unknown {tag} link '{lname}'{did_you_mean(lname, links)}",
                    "a <link> of this file",
                )
            ends[tag] = lname
        if ends["child"] in children:
            raise SNSError.at(
                e.loc, f"link '{ends['child']}' has two parent joints", "a tree (one parent per link)"
            )
        children.add(ends["child"])
        xyz, rot = _origin(e.find("origin"))
        ax = e.find("axis")
        axis = _floats(ax, "xyz", 3, "1 0 0") if ax is not None else np.array([1.0, 0.0, 0.0])
        norm = float(np.linalg.norm(axis))
        if jtype in ("revolute", "continuous", "prismatic") and norm < 1e-9:
            raise SNSError.at(
                ax.loc if ax is not None else e.loc, f"joint '{name}' has a zero axis", "a non-zero axis"
            )
        axis = axis / norm if norm > 0 else axis
        lower, upper = -math.inf, math.inf
        lim = e.find("limit")
        if jtype == "revolute":
            if lim is None:
                raise SNSError.at(
                    e.loc, f"revolute joint '{name}' has no <limit>", "<limit lower=... upper=.../>"
                )
            lower = float(_floats(lim, "lower", 1, "0")[0])
            upper = float(_floats(lim, "upper", 1, "0")[0])
            if lower > upper:
                raise SNSError.at(
                    lim.loc, f"joint '{name}': lower limit {lower} > upper {upper}", "lower <= upper"
                )
        joints[name] = Joint(name, jtype, ends["parent"], ends["child"], xyz, rot, axis, lower, upper, e.loc)
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise SNSError.at(
            robot.loc,
            f"{len(roots)} root links ({', '.join(roots[:5])})",
            "exactly one link without a parent joint",
        )
    model = URDFModel(robot.attrib.get("name", ""), file, links, joints, roots[0])
    model.link_frames()  # checks connectivity
    return model


def dof_count(model: URDFModel, foot_suffix: str = "_tarsus") -> dict[str, int]:
    """Degrees of freedom counted as the SimRoach2 paper does (§2.3), and as simulated.

    The paper: (5 + 3) DOF per leg × 6 + 6 for the body = 54, 30 actuated. Here each tarsus is
    fixed to its tibia in the multibody (36 DOF: 6 base + 30 hinges) and its 3-DOF ball joint
    exists as the point-to-point constraint that sticks it to the ground in stance; in swing the
    massless-like 1 mg tarsus has no dynamics of its own. ``paper_total`` counts the balls.
    """
    hinges = sum(1 for j in model.joints.values() if j.type in ("revolute", "continuous", "prismatic"))
    spherical = sum(1 for j in model.joints.values() if j.type == "spherical")
    feet = sum(1 for n in model.links if n.endswith(foot_suffix))
    balls = 3 * feet if spherical == 0 else 3 * spherical
    multibody = 6 + hinges + 3 * spherical
    return {
        "base": 6,
        "actuated": hinges,
        "tarsus_ball": balls,
        "multibody": multibody,
        "paper_total": 6 + hinges + balls,
    }
