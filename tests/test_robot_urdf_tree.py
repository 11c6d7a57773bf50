"""robot.urdf_tree: the checked kinematic tree of a URDF and the serial chain from a base to a
tip link."""

from __future__ import annotations

from pathlib import Path

import pytest

from casadi_interp.errors import ModelError
from casadi_interp.robot.urdf import load_urdf
from casadi_interp.robot.urdf_tree import build_tree, select_chain
from casadi_interp.robot.urdf_xml import parse_urdf

from .test_urdf import URDF_TREE, URDF_TREE_LEAVES, _two_link, _write


def test_tree_default_tip_lists_leaves(tmp_path):
    path = _write(tmp_path, URDF_TREE)
    with pytest.raises(ModelError, match="leaf links") as ei:
        load_urdf(path)
    for leaf in URDF_TREE_LEAVES:
        assert repr(leaf) in str(ei.value)
    with pytest.raises(ModelError, match="2 leaf links .*'finger', 'finger2'"):
        load_urdf(path, base="link4")
    robot = load_urdf(path, base="link4", tip="finger")
    assert robot.joint_names == ("finger_joint",) and robot.source["tip"] == "finger"


def test_unknown_tip_and_base_list_links(tmp_path):
    path = _write(tmp_path, URDF_TREE)
    with pytest.raises(ModelError, match="unknown tip link 'gripper'") as ei:
        load_urdf(path, base="world", tip="gripper")
    for name in ("'world'", "'link3'", "'flange'", "'finger2'"):
        assert name in str(ei.value)
    with pytest.raises(ModelError, match="unknown base link 'floor'") as ei:
        load_urdf(path, base="floor", tip="flange")
    assert "'camera'" in str(ei.value)


def test_tip_not_below_base(tmp_path):
    path = _write(tmp_path, URDF_TREE)
    with pytest.raises(ModelError, match="not a serial chain between base 'link3' and tip") as ei:
        load_urdf(path, base="link3", tip="camera")
    assert "'sensor_arm'" in str(ei.value)  # the links that are below the base
    with pytest.raises(ModelError, match="not a serial chain"):
        load_urdf(path, base="flange", tip="link1")  # reversed


def test_bad_tree_structure(tmp_path):
    dangling = _two_link(
        '<joint name="b" type="fixed"><parent link="l1"/><child link="l9"/></joint>'
    )
    with pytest.raises(ModelError, match="unknown child link 'l9'") as ei:
        load_urdf(_write(tmp_path, dangling, "a.urdf"))
    assert '<link name="l9"/>' in str(ei.value)  # what would fix it
    two_parents = _two_link(
        '<joint name="b" type="fixed"><parent link="base"/><child link="l1"/></joint>'
    )
    with pytest.raises(ModelError, match="child of two joints"):
        load_urdf(_write(tmp_path, two_parents, "b.urdf"))
    two_roots = _two_link()  # l2 is not attached: two roots
    with pytest.raises(ModelError, match="2 root links .*'base', 'l2'"):
        load_urdf(_write(tmp_path, two_roots, "c.urdf"))
    cycle = """<robot name="c"><link name="a"/><link name="b"/><link name="r"/>
  <joint name="ra" type="fixed"><parent link="r"/><child link="r2"/></joint>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>
  <link name="r2"/></robot>"""
    with pytest.raises(ModelError, match="cycle"):
        load_urdf(_write(tmp_path, cycle, "d.urdf"), base="r")


BRANCHED = """<robot name="y">
  <link name="root"/><link name="hub"/><link name="left"/><link name="left_tip"/>
  <link name="right"/>
  <joint name="a" type="revolute"><parent link="root"/><child link="hub"/></joint>
  <joint name="l" type="revolute"><parent link="hub"/><child link="left"/></joint>
  <joint name="lt" type="fixed"><parent link="left"/><child link="left_tip"/></joint>
  <joint name="r" type="prismatic"><parent link="hub"/><child link="right"/></joint>
</robot>"""


def test_chain_selection_on_a_branched_tree(tmp_path):
    urdf, _ = parse_urdf(_write(tmp_path, BRANCHED))
    tree = build_tree(urdf, "y")
    assert tree.roots() == ["root"]
    assert tree.subtree("hub") == ["hub", "left", "left_tip", "right"]  # depth first, file order
    base, tip, chain = select_chain(tree, None, "left_tip", "y")
    assert (base, tip, [j.name for j in chain]) == ("root", "left_tip", ["a", "l", "lt"])
    _, _, chain = select_chain(tree, "hub", "right", "y")
    assert [j.name for j in chain] == ["r"]
    assert select_chain(tree, "left", None, "y")[1] == "left_tip"  # the only leaf below left
    with pytest.raises(ModelError, match=r"2 leaf links \('left_tip', 'right'\) along different"
                       " moving joints; pass tip="):
        select_chain(tree, None, None, "y")
    with pytest.raises(ModelError, match="'right' is not below 'left'"):
        select_chain(tree, "left", "right", "y")
    assert tree.path("left", "right") is None


SERIAL_WITH_FRAMES = """<robot name="s">
  <link name="root"/><link name="l1"/><link name="l2"/><link name="cam"/><link name="ee"/>
  <link name="mark"/>
  <joint name="a" type="revolute"><parent link="root"/><child link="l1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="c" type="fixed"><parent link="l1"/><child link="cam"/></joint>
  <joint name="b" type="prismatic"><parent link="l1"/><child link="l2"/>
    <limit lower="0" upper="1" velocity="1" effort="1"/></joint>
  <joint name="e" type="fixed"><parent link="l2"/><child link="ee"/></joint>
  <joint name="m" type="fixed"><parent link="root"/><child link="mark"/></joint>
  %s
</robot>"""


def test_one_serial_arm_with_fixed_frames_ends_at_its_flange_or_last_moving_link(tmp_path):
    """Leaves that hang off one serial arm by fixed joints (a camera, a marker, an end frame)
    do not make the tip ambiguous: a leaf named like a flange ("tool0", "flange") is the tip,
    else the child of the chain's last moving joint. The UR5's URDF ends at tool0."""
    urdf, _ = parse_urdf(_write(tmp_path, SERIAL_WITH_FRAMES % ""))
    tree = build_tree(urdf, "s")
    base, tip, chain = select_chain(tree, None, None, "s")
    assert (base, tip, [j.name for j in chain]) == ("root", "l2", ["a", "b"])
    flanged = SERIAL_WITH_FRAMES % ('<link name="tool0"/><joint name="t" type="fixed">'
                                    '<parent link="ee"/><child link="tool0"/></joint>')
    urdf, _ = parse_urdf(_write(tmp_path, flanged, "f.urdf"))
    assert select_chain(build_tree(urdf, "f"), None, None, "f")[1] == "tool0"
    ur5 = load_urdf(Path(__file__).parent / "data" / "ur5.urdf")
    assert ur5.source["tip"] == "tool0" and ur5.dof == 6
