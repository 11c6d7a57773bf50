"""The kinematic tree of a parsed URDF, checked (unique names, known links, no cycles), and
the serial chain between a base and a tip link."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ModelError


@dataclass
class Tree:
    """Kinematic tree of a URDF: links, and joints indexed by child and by parent link."""

    links: dict  # link name -> the parsed link (urdf_xml)
    parent_joint: dict  # child link name -> the parsed joint above it
    child_joints: dict  # parent link name -> [its child joints, ...] (file order)

    def names(self) -> list[str]:
        return list(self.links)

    def roots(self) -> list[str]:
        return [n for n in self.links if n not in self.parent_joint]

    def subtree(self, base: str) -> list[str]:
        """Links at or below ``base``, depth first (file order)."""
        out, stack, seen = [], [base], set()
        while stack:
            n = stack.pop()
            if n in seen:  # only reachable through a cycle, which build_tree rejects
                continue
            seen.add(n)
            out.append(n)
            stack.extend(j.child for j in reversed(self.child_joints.get(n, [])))
        return out

    def path(self, base: str, tip: str) -> list | None:
        """Joints from ``base`` down to ``tip``, or None when tip is not below base."""
        joints, n = [], tip
        while n != base:
            j = self.parent_joint.get(n)
            if j is None:
                return None
            joints.append(j)
            n = j.parent
        return joints[::-1]


def fmt_names(names) -> str:
    return ", ".join(repr(n) for n in names)


def build_tree(robot, where: str) -> Tree:
    """The tree of a parsed URDF (``urdf_xml.parse_urdf``); a malformed one is a ModelError."""
    links: dict = {}
    for link in robot.links:
        if link.name in links:
            raise ModelError(f"{where}: link {link.name!r} is defined twice")
        links[link.name] = link
    if not links:
        raise ModelError(f"{where}: the URDF has no links")
    parent_joint: dict = {}
    child_joints: dict = {}
    seen_joints: set = set()
    for j in robot.joints:
        if j.name in seen_joints:
            raise ModelError(f"{where}: joint {j.name!r} is defined twice")
        seen_joints.add(j.name)
        for role, ln in (("parent", j.parent), ("child", j.child)):
            if ln not in links:
                raise ModelError(
                    f"{where}: joint {j.name!r} has unknown {role} link {ln!r};"
                    f" links: {fmt_names(links)} (every link a joint names must be declared:"
                    f" add <link name=\"{ln}\"/> to the file, as urdfdom and Pinocchio"
                    " require too)"
                )
        if j.child in parent_joint:
            raise ModelError(
                f"{where}: link {j.child!r} is the child of two joints"
                f" ({parent_joint[j.child].name!r} and {j.name!r}); a URDF must be a tree"
            )
        parent_joint[j.child] = j
        child_joints.setdefault(j.parent, []).append(j)
    tree = Tree(links, parent_joint, child_joints)
    # every link must reach a root: otherwise the joints form a cycle
    for name in links:
        n, steps = name, 0
        while n in parent_joint:
            n = parent_joint[n].parent
            steps += 1
            if steps > len(links):
                raise ModelError(f"{where}: the joints form a cycle through link {name!r}")
    return tree


#: flange frame names, preferred as the default tip (ROS-Industrial's REP 199 names the flange
#: ``tool0``); then the arm's end where one serial arm carries only fixed frames
FLANGE_NAMES = ("tool0", "flange")
_MOVING = ("revolute", "continuous", "prismatic")


def default_tip(tree: Tree, base: str, leaves: list[str], where: str) -> str:
    """The tip when none is given: the only leaf below ``base``; else a leaf named like a
    flange (:data:`FLANGE_NAMES`); else, when every leaf hangs off one serial arm (their moving
    joints are all prefixes of one chain), the child link of that chain's last moving joint —
    the frames fixed beyond it differ only by a fixed transform, which a tool states. Two
    branches that move apart (two fingers, two arms) are a ModelError asking for ``tip=``."""
    if len(leaves) == 1:
        return leaves[0]
    for name in FLANGE_NAMES:
        if name in leaves:
            return name
    seqs = {leaf: [j for j in tree.path(base, leaf) or [] if j.type in _MOVING]
            for leaf in leaves}  # fmt: skip
    longest = max(seqs.values(), key=len, default=[])
    names = [j.name for j in longest]
    if longest and all([j.name for j in s] == names[: len(s)] for s in seqs.values()):
        return longest[-1].child
    raise ModelError(
        f"{where}: the tree below base {base!r} branches into {len(leaves)} leaf links"
        f" ({fmt_names(leaves)}) along different moving joints; pass tip= the link the chain"
        " should end at (any link, not only a leaf)"
    )


def select_chain(
    tree: Tree, base: str | None, tip: str | None, where: str
) -> tuple[str, str, list]:
    """(base, tip, the joints from base down to tip): ``base`` defaults to the only root link,
    ``tip`` to :func:`default_tip`."""
    if base is None:
        roots = tree.roots()
        if len(roots) != 1:
            raise ModelError(
                f"{where}: {len(roots)} root links ({fmt_names(roots)}); pass base= one of them"
            )
        base = roots[0]
    elif base not in tree.links:
        raise ModelError(f"{where}: unknown base link {base!r}; links: {fmt_names(tree.names())}")
    below = tree.subtree(base)
    if tip is None:
        tip = default_tip(tree, base, [n for n in below if not tree.child_joints.get(n)], where)
    elif tip not in tree.links:
        raise ModelError(f"{where}: unknown tip link {tip!r}; links: {fmt_names(tree.names())}")
    chain = tree.path(base, tip)
    if chain is None:
        raise ModelError(
            f"{where}: not a serial chain between base {base!r} and tip {tip!r}: {tip!r} is not"
            f" below {base!r}; links below {base!r}: {fmt_names(below)}"
        )
    return base, tip, chain
