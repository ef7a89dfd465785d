"""Which bodies of an imported file are the feet, hands, torso and pelvis, and which joints are the legs.

Names first, in the schemes humanoid files use (sides as l_/left_/L_ prefixes or _l/_L suffixes, LLEG-style
fused prefixes, camelCase; parts as foot/sole/ankle/toe, hand/palm/wrist, torso/chest/trunk/body, pelvis/waist/
base_link), then the body tree and the zero pose where names say nothing: the legs are the joints from each foot
up to where the two legs meet, and a foot no name reveals is the lowest colliding body on its side. Every guess
is reported (`Parts.how`), so that `spotter robots check` can show it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import mujoco
import numpy as np

FOOT_WORDS = ("foot", "sole", "ankle", "ank", "toe")
HAND_WORDS = ("hand", "palm", "gripper", "wrist", "forearm", "farm", "elbow")
TORSO_WORDS = ("utorso", "upper_torso", "torso", "chest", "trunk", "body", "waist", "base_link")
PELVIS_WORDS = ("pelvis", "waist", "hip", "base_link", "base", "root")
# words that may follow a fused side letter (LLEG_LINK5, Lfoot, rknee)
_PART_WORDS = ("leg", "arm", "hip", "thigh", "knee", "shin", "shank", "calf", "ankle", "ank", "foot", "sole", "toe")
_PART_WORDS += ("hand", "palm", "wrist", "elbow", "shoulder", "forearm", "clav", "scap")
_SIDES = {"left": ("l", "left"), "right": ("r", "right")}


def tokens(name: str) -> list[str]:
    """Lower-case words of a name: split at _ - . spaces, digits and camelCase humps (LeftFoot -> left, foot)."""
    words = re.findall(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+", name)
    return [w.lower() for w in words]


def side_of(name: str) -> str | None:
    """'left', 'right' or None (no side, or both)."""
    found = set()
    words = tokens(name)
    for side, marks in _SIDES.items():
        if any(w in marks for w in words):
            found.add(side)
        # a side letter fused to a part word: LLEG, lfoot, Rknee
        if words and words[0][:1] == marks[0] and words[0][1:] in _PART_WORDS:
            found.add(side)
    return found.pop() if len(found) == 1 else None


def word_rank(name: str, words: tuple[str, ...]) -> int | None:
    """Index of the first of `words` that the name contains (lower case), None if none."""
    low = name.lower()
    for i, word in enumerate(words):
        if word in low:
            return i
    return None


@dataclass
class Parts:
    """The named places of a robot; `how` says for each what decided it, `missing` what could not be found."""

    feet: tuple[str, str] | None
    hands: tuple[str, str] | None
    torso: str
    pelvis: str
    leg_joints: tuple[str, ...]
    how: dict[str, str] = field(default_factory=dict)  # role -> "config", "name" or what else decided it
    missing: list[str] = field(default_factory=list)

    def named(self) -> dict[str, object]:
        """Role -> body (joints for the legs), None where not found: the roles of `how` and `missing`."""
        feet, hands = self.feet or (None, None), self.hands or (None, None)
        return {
            "left_foot": feet[0],
            "right_foot": feet[1],
            "left_hand": hands[0],
            "right_hand": hands[1],
            "torso": self.torso,
            "pelvis": self.pelvis,
            "leg_joints": list(self.leg_joints) or None,
        }


class BodyTree:
    """Names, depths, parents and collision geometry of a compiled model's bodies, with its zero-pose kinematics."""

    def __init__(self, model: mujoco.MjModel, root: int):
        self.model, self.root = model, root
        self.names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or "" for b in range(model.nbody)]
        self.data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, self.data)
        colliding = (model.geom_contype | model.geom_conaffinity) != 0
        self.colliding = {int(b) for b in model.geom_bodyid[colliding]}

    def id(self, name: str) -> int:
        return self.names.index(name)

    def depth(self, b: int) -> int:
        d = 0
        while b > 0:
            b, d = int(self.model.body_parentid[b]), d + 1
        return d

    def path_up(self, b: int) -> list[int]:
        """b, its parent, ... up to the world (excluded)."""
        out = []
        while b > 0:
            out.append(b)
            b = int(self.model.body_parentid[b])
        return out

    def lateral(self, b: int) -> float:
        """The body's sideways offset from the root in the root's frame (+: left), in the zero pose."""
        d, r = self.data, self.root
        return float((d.xmat[r].reshape(3, 3).T @ (d.xpos[b] - d.xpos[r]))[1])

    def bottom(self, b: int) -> float:
        """Lowest world z of the body's geoms' bounding spheres in the zero pose."""
        geoms = np.flatnonzero(self.model.geom_bodyid == b)  # a colliding body: at least one
        return float(min(self.data.geom_xpos[g][2] - self.model.geom_rbound[g] for g in geoms))

    def robot_bodies(self) -> list[int]:
        """The root and its descendants."""
        return [b for b in range(1, self.model.nbody) if self.root in self.path_up(b)]

    def children(self, b: int) -> list[int]:
        return [c for c in range(1, self.model.nbody) if int(self.model.body_parentid[c]) == b and c != b]

    def subtree_collides(self, b: int) -> bool:
        return b in self.colliding or any(self.subtree_collides(c) for c in self.children(b))

    def chain_end(self, b: int) -> int:
        """The last body of the chain below `b` that carries collision geometry: a name says "ankle" on both the
        ankle's pitch and roll links, and the sole hangs on the last one. The descent stops where the chain
        branches into several colliding children (toes) or ends."""
        last, cur = b, b
        while True:
            kids = [c for c in self.children(cur) if self.subtree_collides(c)]
            if len(kids) != 1:
                return last
            cur = kids[0]
            if cur in self.colliding:
                last = cur


def _by_name(
    tree: BodyTree, side: str | None, words: tuple[str, ...], prefer_colliding: bool, min_mass: float = 0.0
) -> int | None:
    """The body on `side` (None: no side) whose name holds the earliest of `words`; then colliding ones first (for
    feet), then bodies of at least `min_mass` of the robot's mass (a camera frame named after the torso is not
    the torso), then the shallowest (a hand before its fingers)."""
    best, best_key = None, None
    total = float(tree.model.body_subtreemass[tree.root])
    for b in tree.robot_bodies():
        rank = word_rank(tree.names[b], words)
        if rank is None or side_of(tree.names[b]) != side:
            continue
        light = float(tree.model.body_mass[b]) < min_mass * total
        key = (prefer_colliding and b not in tree.colliding, rank, light, tree.depth(b))
        if best_key is None or key < best_key:
            best, best_key = b, key
    return best


def _lowest_on_side(tree: BodyTree, side: str) -> int | None:
    sign = 1.0 if side == "left" else -1.0
    candidates = [b for b in tree.robot_bodies() if b in tree.colliding and sign * tree.lateral(b) > 1e-3]
    return min(candidates, key=tree.bottom) if candidates else None


def _arm_end(tree: BodyTree, side: str, feet: tuple[str, str] | None) -> int | None:
    """The deepest body on `side` outside the legs (the end of its arm), for names that say nothing."""
    legs: set[int] = set()
    for foot in feet or ():
        legs |= set(tree.path_up(tree.id(foot)))
    sign = 1.0 if side == "left" else -1.0
    shared = set(tree.path_up(tree.id(feet[0]))) & set(tree.path_up(tree.id(feet[1]))) if feet else set()
    candidates = [
        b for b in tree.robot_bodies() if sign * tree.lateral(b) > 1e-3 and not (set(tree.path_up(b)) & (legs - shared))
    ]
    return max(candidates, key=lambda b: (tree.depth(b), sign * tree.lateral(b))) if candidates else None


def _pair(tree: BodyTree, what: str, words: tuple[str, ...], parts: Parts, user: dict) -> tuple[str, str] | None:
    """Left and right bodies of a kind ("foot", "hand"): from the config, else by name, else (feet) by height."""
    plural = f"{what}s" if what != "foot" else "feet"
    if plural in user:
        parts.how[f"left_{what}"] = parts.how[f"right_{what}"] = "config"
        return user[plural][0], user[plural][1]
    found: list[str | None] = []
    for side in ("left", "right"):
        key = f"{side}_{what}"
        if key in user:
            found.append(user[key])
            parts.how[key] = "config"
            continue
        b = _by_name(tree, side, words, prefer_colliding=what == "foot")
        if b is not None and what == "foot" and (end := tree.chain_end(b)) != b:
            parts.how[key] = f"the last colliding body below {tree.names[b]!r}, which its name calls a foot"
            b = end
        elif b is not None:
            parts.how[key] = "name"
        elif what == "foot" and (b := _lowest_on_side(tree, side)) is not None:
            parts.how[key] = f"the lowest colliding body on the {side}: no name says foot"
        elif what == "hand" and (b := _arm_end(tree, side, parts.feet)) is not None:
            parts.how[key] = f"the end of the {side} chain that is not a leg: no name says hand"
        found.append(None if b is None else tree.names[b])
        if b is None:
            parts.missing.append(key)
    left, right = found
    if left is None or right is None:
        return None
    if left == right:  # one body for both sides: not a pair
        parts.missing.extend((f"left_{what}", f"right_{what}"))
        return None
    return left, right


LIGHT_SHARE = 0.02  # a body under this share of the robot's mass is a frame or a sensor, not a torso or pelvis


def _single(tree: BodyTree, key: str, words: tuple[str, ...], parts: Parts, user: dict) -> str:
    if key in user:
        parts.how[key] = "config"
        return user[key]
    b = _by_name(tree, None, words, prefer_colliding=False, min_mass=LIGHT_SHARE)
    if b is None:
        parts.how[key] = f"the root body: no name says {key}"
        return tree.names[tree.root]
    parts.how[key] = "name"
    return tree.names[b]


def leg_chain(model: mujoco.MjModel, feet: tuple[str, str]) -> tuple[str, ...]:
    """Hinge joints from each foot up to (excluding) the body where the two legs meet, hip first, left leg first."""
    tree_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f) for f in feet]
    paths = []
    for b in tree_ids:
        path = []
        while b > 0:
            path.append(b)
            b = int(model.body_parentid[b])
        paths.append(path)
    shared = set(paths[0]) & set(paths[1])
    out: list[str] = []
    for path in paths:
        leg = [b for b in path if b not in shared][::-1]
        for b in leg:
            for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
                if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                    out.append(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j))
    return tuple(out)


def infer_parts(model: mujoco.MjModel, root: int, user: dict) -> Parts:
    """Feet, hands, torso, pelvis and leg joints of the robot under body `root`; config keys win."""
    tree = BodyTree(model, root)
    parts = Parts(feet=None, hands=None, torso="", pelvis="", leg_joints=())
    parts.feet = _pair(tree, "foot", FOOT_WORDS, parts, user)
    parts.hands = _pair(tree, "hand", HAND_WORDS, parts, user)
    parts.torso = _single(tree, "torso", TORSO_WORDS, parts, user)
    parts.pelvis = _single(tree, "pelvis", PELVIS_WORDS, parts, user)
    if "leg_joints" in user:
        parts.leg_joints, parts.how["leg_joints"] = tuple(user["leg_joints"]), "config"
    elif parts.feet is not None and all(f in tree.names for f in parts.feet):
        parts.leg_joints = leg_chain(model, parts.feet)
        parts.how["leg_joints"] = "the joints from each foot up to where the legs meet"
    if not parts.leg_joints and parts.feet is not None:
        parts.missing.append("leg_joints")
    return parts
