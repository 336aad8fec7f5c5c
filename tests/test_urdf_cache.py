"""A URDF/xacro gripper is parsed once per process for each choice of its non-joint options: a
sweep over ``opening`` (seven values) reads the file once and loads each mesh once, and gives
the grippers a fresh import gives; a changed file, include or mesh, or another plane, xacro
argument or package search, is read again.  Counted by wrapping the parser and the mesh loader."""

import os

import numpy as np
import pytest

pytest.importorskip("yourdfpy")
trimesh = pytest.importorskip("trimesh")
pytest.importorskip("xacro")

from ebcage.importing import FileSpecs, load_gripper, meshes, urdf  # noqa: E402
from ebcage.library.sweep import parameter_sweep, parse_sweep_param  # noqa: E402

FINGER = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="finger" params="side sign">
    <link name="${side}"><collision><geometry><mesh filename="package://cached_hand/meshes/finger.stl"/></geometry>
    </collision></link>
    <joint name="${side}_slide" type="prismatic"><parent link="palm"/><child link="${side}"/>
      <origin xyz="${sign*0.02} 0 0"/><axis xyz="${sign} 0 0"/>
      <limit lower="0" upper="$(arg stroke)" effort="1" velocity="1"/></joint>
  </xacro:macro>
</robot>
"""
HAND = """<?xml version="1.0"?>
<robot name="cached_hand" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="stroke" default="0.05"/>
  <xacro:include filename="$(find cached_hand)/urdf/finger.xacro"/>
  <link name="palm"><collision><origin xyz="0 0 -0.01"/><geometry><box size="0.16 0.04 0.02"/></geometry></collision>
  </link>
  <xacro:finger side="left" sign="-1"/>
  <xacro:finger side="right" sign="1"/>
</robot>
"""


@pytest.fixture
def hand(tmp_path, monkeypatch):
    """A ROS package with a xacro hand (an include, a package:// mesh used by both fingers); the
    parses and mesh loads of the test counted in ``counts``."""
    pkg = tmp_path / "cached_hand"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "package.xml").write_text("<package format='2'><name>cached_hand</name></package>")
    box = trimesh.creation.box(extents=[0.02, 0.04, 0.10])
    box.apply_translation([0.0, 0.0, 0.05])
    box.export(pkg / "meshes" / "finger.stl")
    (pkg / "urdf" / "finger.xacro").write_text(FINGER)
    (pkg / "urdf" / "hand.urdf.xacro").write_text(HAND)
    urdf.clear_cache()
    counts = {"parses": 0, "meshes": 0}
    read_robot, load_mesh = urdf.read_robot, meshes.load_mesh

    def counted_read(*a, **k):
        counts["parses"] += 1
        return read_robot(*a, **k)

    def counted_load(*a, **k):
        counts["meshes"] += 1
        return load_mesh(*a, **k)
    monkeypatch.setattr(urdf, "read_robot", counted_read)
    monkeypatch.setattr(meshes, "load_mesh", counted_load)
    yield pkg, counts
    urdf.clear_cache()


def _shapes(spec):
    return [np.asarray(s) for s, _ in load_gripper(spec).shapes]


def test_a_seven_value_opening_sweep_parses_the_xacro_once(hand):
    pkg, counts = hand
    spec = f"{pkg}/urdf/hand.urdf.xacro:plane=x,z,offset=0.01"
    r = parameter_sweep(parse_sweep_param("opening=0.04:0.07:7"), "L:size=0.03,thickness=0.01", spec, "gravity",
                        samples=1_000, specs=FileSpecs())
    assert len(r.rows) == 7
    assert counts == {"parses": 1, "meshes": 2}  # the file once; the mesh once per finger link
    # each point is the gripper a fresh import of its spec gives
    for row in (r.rows[0], r.rows[-1]):
        cached = _shapes(row["gripper"])
        urdf.clear_cache()
        fresh = _shapes(row["gripper"])
        assert len(cached) == len(fresh) and all(np.array_equal(a, b) for a, b in zip(cached, fresh))
    assert counts["parses"] == 3


def test_the_cli_sweep_parses_once(hand, capsys, monkeypatch, tmp_path):
    from ebcage.cli import main
    pkg, counts = hand
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--object", "L:size=0.03,thickness=0.01", "--gripper",
                 f"{pkg}/urdf/hand.urdf.xacro:plane=x,z,offset=0.01", "--potential", "gravity",
                 "--param", "opening=0.04:0.07:7", "--samples", "1000", "--quiet", "--out", "s.json"]) == 0
    assert counts["parses"] == 1, capsys.readouterr().err


def test_joint_options_reuse_the_model_and_the_others_do_not(hand):
    pkg, counts = hand
    base = f"{pkg}/urdf/hand.urdf.xacro:plane=x,z,offset=0.01"
    for extra in ("opening=0.05", "opening=0.06", "closure=0.5", "left_slide=0.01", "joints=left_slide:0.02"):
        load_gripper(f"{base},{extra}")
    assert counts["parses"] == 1
    load_gripper(f"{base},opening=0.05,xacro_args=stroke:0.04")  # another document
    assert counts["parses"] == 2
    load_gripper(f"{pkg}/urdf/hand.urdf.xacro:plane=x,z,offset=-0.005,opening=0.05")  # same document, other cut
    assert counts["parses"] == 2 and counts["meshes"] == 6  # its links loaded and placed again


@pytest.mark.parametrize("changed", ["urdf/hand.urdf.xacro", "urdf/finger.xacro", "meshes/finger.stl"])
def test_a_changed_file_include_or_mesh_is_read_again(hand, changed):
    """Even a rewrite of the same size with the old modification time (within the clock's tick)."""
    pkg, counts = hand
    spec = f"{pkg}/urdf/hand.urdf.xacro:plane=x,z,offset=0.01,opening=0.05"
    before = _shapes(spec)
    f = pkg / changed
    old = f.stat()
    if changed.endswith(".stl"):  # a wider finger, as many faces
        box = trimesh.creation.box(extents=[0.03, 0.04, 0.10])
        box.apply_translation([0.0, 0.0, 0.05])
        box.export(f)
    else:  # a longer stroke, a lighter finger: as many bytes
        f.write_text(f.read_text().replace('default="0.05"', 'default="0.06"').replace('effort="1"', 'effort="2"'))
    os.utime(f, ns=(old.st_atime_ns, old.st_mtime_ns))
    assert f.stat().st_size == old.st_size and f.stat().st_mtime_ns == old.st_mtime_ns
    after = _shapes(spec)
    assert counts == ({"parses": 1, "meshes": 4} if changed.endswith(".stl") else {"parses": 2, "meshes": 4})
    if changed.endswith(".stl"):
        assert not np.array_equal(before[1], after[1])


def test_another_package_search_is_another_model(hand, monkeypatch, tmp_path):
    pkg, counts = hand
    spec = f"{pkg}/urdf/hand.urdf.xacro:opening=0.05"
    load_gripper(spec)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "elsewhere"))
    load_gripper(spec)
    assert counts["parses"] == 2
    urdf.clear_cache()
    load_gripper(spec)
    assert counts["parses"] == 3


def test_a_xacro_document_is_one_per_environment(hand, monkeypatch):
    """xacro's $(optenv NAME) reads any variable: another value is another document."""
    pkg, counts = hand
    f = pkg / "urdf" / "hand.urdf.xacro"
    f.write_text(f.read_text().replace('default="0.05"', 'default="$(optenv CACHED_HAND_STROKE 0.05)"'))
    spec = f"{pkg}/urdf/hand.urdf.xacro:closure=0"  # every slide at its open limit: the stroke
    assert load_gripper(spec).source["joints"]["left_slide"] == pytest.approx(0.05)
    monkeypatch.setenv("CACHED_HAND_STROKE", "0.03")
    assert load_gripper(spec).source["joints"]["left_slide"] == pytest.approx(0.03)
    assert counts["parses"] == 2


def test_a_link_posed_again_is_not_projected_again(hand, monkeypatch):
    """``closure`` finds each joint's open and closed ends from footprints of the hand: a second
    closure value reuses them and the palm, projecting only the fingers at their new poses, and
    gives the shapes a fresh import gives."""
    pkg, counts = hand
    cuts = {"n": 0}
    section = meshes.section

    def counted_section(*a, **k):
        cuts["n"] += 1
        return section(*a, **k)
    monkeypatch.setattr(meshes, "section", counted_section)
    spec = f"{pkg}/urdf/hand.urdf.xacro:plane=x,z,offset=0.01"
    load_gripper(f"{spec},closure=0.25")
    first = cuts["n"]
    assert first >= 7  # the hand, each slide at both ends, the fingers at 0.25
    load_gripper(f"{spec},closure=0.25")
    assert cuts["n"] == first  # the same poses: nothing projected again
    again = _shapes(f"{spec},closure=0.75")
    assert cuts["n"] - first == 2  # the two fingers at their new poses only
    urdf.clear_cache()
    fresh = _shapes(f"{spec},closure=0.75")
    assert cuts["n"] - first > 2 + 2  # a fresh model projects everything again
    assert len(again) == len(fresh) and all(np.array_equal(a, b) for a, b in zip(again, fresh))
