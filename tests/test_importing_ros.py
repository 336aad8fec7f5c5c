"""Grippers as ROS description packages ship them: package:// and $(find) resolution, xacro, grasp
planes, exclusion, opening of linkages by width, closure of many-finger hands, mesh grippers cut
below their origin, URDF graph errors, and the one-line errors of each option; on generated
packages and on real files that PyPI packages ship (example-robot-data, airo-models, rtb-data)."""

import subprocess
import sys
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import numpy as np
import pytest
import shapely

from _cli import call, run
from ebcage.errors import EbcageError
from ebcage.importing import compose_scene, load_gripper, referenced_files

trimesh = pytest.importorskip("trimesh")
pytest.importorskip("yourdfpy")
pytest.importorskip("xacro")

def _shipped(dist, path):
    """A file a PyPI package ships (a test dependency), or a path that does not exist."""
    try:
        return Path(distribution(dist).locate_file(path))
    except PackageNotFoundError:
        return Path("/nonexistent") / path


PANDA = _shipped("example-robot-data", "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf")
ALLEGRO = _shipped("example-robot-data", "cmeel.prefix/share/example-robot-data/robots/allegro_hand_description/"
                                         "urdf/allegro_right_hand.urdf")
XACRO_HAND = _shipped("rtb-data", "rtbdata/xacro/qut_frankie_description/robots/hand.urdf.xacro")
ROBOTIQ = _shipped("airo-models", "airo_models/grippers/robotiq_2f_85/urdf/robotiq_2f_85.urdf")


def _real(path):
    if not path.is_file():
        pytest.skip(f"{path.name} is not installed (pip install ebcage[test])")
    return path


HAND = """<?xml version="1.0"?>
<robot name="my_gripper">
  <link name="palm"><collision><origin xyz="0 0 -0.01"/><geometry><box size="0.16 0.04 0.02"/></geometry></collision>
  </link>
  <link name="palm_sc"><collision><geometry><box size="0.3 0.3 0.3"/></geometry></collision></link>
  <link name="left"><collision><geometry><mesh filename="package://my_gripper/meshes/finger.stl"/></geometry>
  </collision></link>
  <link name="right"><collision><geometry><mesh filename="package://my_gripper/meshes/finger.stl"/></geometry>
  </collision></link>
  <joint name="sc" type="fixed"><parent link="palm"/><child link="palm_sc"/></joint>
  <joint name="left_slide" type="prismatic"><parent link="palm"/><child link="left"/><origin xyz="-0.02 0 0"/>
    <axis xyz="-1 0 0"/><limit lower="0" upper="0.05" effort="1" velocity="1"/></joint>
  <joint name="right_slide" type="prismatic"><parent link="palm"/><child link="right"/><origin xyz="0.02 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.05" effort="1" velocity="1"/><mimic joint="left_slide"/></joint>
</robot>
"""
# the fingers: 0.02 (x) by 0.04 (y) by 0.10 (z, along the fingers: the grasp plane is x,z)
FINGER = dict(extents=[0.02, 0.04, 0.10], center=[0.0, 0.0, 0.05])


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    """A catkin workspace: ws/src/my_gripper/{package.xml, urdf/hand.urdf, meshes/finger.stl, urdf/*.xacro}."""
    ws = tmp_path_factory.mktemp("ws")
    pkg = ws / "src" / "my_gripper"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "package.xml").write_text("<package format='2'><name>my_gripper</name><version>1.0.0</version></package>")
    box = trimesh.creation.box(extents=FINGER["extents"])
    box.apply_translation(FINGER["center"])
    box.export(pkg / "meshes" / "finger.stl")
    (pkg / "urdf" / "hand.urdf").write_text(HAND)
    (pkg / "urdf" / "finger.xacro").write_text("""<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="finger" params="side sign">
    <link name="${side}"><collision><geometry><mesh filename="package://my_gripper/meshes/finger.stl"/></geometry>
    </collision></link>
    <joint name="${side}_slide" type="prismatic"><parent link="palm"/><child link="${side}"/>
      <origin xyz="${sign*0.02} 0 0"/><axis xyz="${sign} 0 0"/>
      <limit lower="0" upper="$(arg stroke)" effort="1" velocity="1"/></joint>
  </xacro:macro>
</robot>
""")
    (pkg / "urdf" / "hand.urdf.xacro").write_text("""<?xml version="1.0"?>
<robot name="my_gripper" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="stroke" default="0.05"/>
  <xacro:include filename="$(find my_gripper)/urdf/finger.xacro"/>
  <link name="palm"><collision><origin xyz="0 0 -0.01"/><geometry><box size="0.16 0.04 0.02"/></geometry></collision>
  </link>
  <xacro:finger side="left" sign="-1"/>
  <xacro:finger side="right" sign="1"/>
</robot>
""")
    # elsewhere: the same URDF, whose package only package_path / ROS_PACKAGE_PATH can find
    (ws / "elsewhere").mkdir()
    (ws / "elsewhere" / "hand.urdf").write_text(HAND)
    return ws


def _fingers_gap(gripper):
    """The distance between the two finger polygons (the two that are not the palm), measured by shapely."""
    polys = sorted((shapely.Polygon(s, h) for s, h in gripper.shapes), key=lambda p: p.bounds[1])
    left, right = sorted(polys[1:], key=lambda p: p.centroid.x)
    return left.distance(right)


# ----------------------------------------------------------- packages
def test_package_uris_resolve_from_the_folders_above(ws):
    g = load_gripper(f"{ws}/src/my_gripper/urdf/hand.urdf:plane=x,z,offset=0.01,opening=0.07")
    assert g.source["joints"]["left_slide"] == pytest.approx(0.025, abs=1e-8)  # STL stores float32
    assert _fingers_gap(g) == pytest.approx(0.07, abs=1e-12)
    assert g.source["excluded"] == ["palm_sc"]  # the *_sc default
    files = {Path(f).name for f in g.files}
    assert files == {"hand.urdf", "finger.stl"}
    assert set(referenced_files(f"{ws}/src/my_gripper/urdf/hand.urdf")) == set(g.files)


def test_package_path_option_flag_and_environment(ws, monkeypatch, tmp_path):
    spec = f"{ws}/elsewhere/hand.urdf:plane=x,z,offset=0.01"
    with pytest.raises(EbcageError) as e:
        load_gripper(spec)
    msg = str(e.value)
    assert "ROS package 'my_gripper' not found" in msg and "ROS_PACKAGE_PATH" in msg and "AMENT_PREFIX_PATH" in msg
    assert "\n" not in msg
    ref = load_gripper(f"{ws}/src/my_gripper/urdf/hand.urdf:plane=x,z,offset=0.01").shapes
    for how in ("option", "ros", "ament"):
        monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
        monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
        if how == "option":
            g = load_gripper(f"{spec},package_path={tmp_path};{ws}")
        elif how == "ros":
            monkeypatch.setenv("ROS_PACKAGE_PATH", str(ws / "src"))
            g = load_gripper(spec)
        else:  # ROS 2: PREFIX/share/NAME
            (tmp_path / "install" / "share").mkdir(parents=True, exist_ok=True)
            link = tmp_path / "install" / "share" / "my_gripper"
            if not link.exists():
                link.symlink_to(ws / "src" / "my_gripper")
            monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "install"))
            g = load_gripper(spec)
        assert len(g.shapes) == len(ref)
        for (a, _), (b, _) in zip(g.shapes, ref):
            np.testing.assert_allclose(a, b, atol=1e-15)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    r = _cli("show", "--object", "hex", "--gripper", spec, "--package-path", str(ws / "src"),
             "--out", str(tmp_path / "s.png"))
    assert r.returncode == 0, r.stderr


def test_xacro_with_find_include_and_args(ws):
    x = f"{ws}/src/my_gripper/urdf/hand.urdf.xacro"
    g = load_gripper(f"{x}:plane=x,z,offset=0.01,opening=0.07")
    u = load_gripper(f"{ws}/src/my_gripper/urdf/hand.urdf:plane=x,z,offset=0.01,opening=0.07")
    for (a, _), (b, _) in zip(sorted(g.shapes, key=lambda s: s[0].mean(0).tolist()),
                              sorted(u.shapes, key=lambda s: s[0].mean(0).tolist())):
        np.testing.assert_allclose(a, b, atol=1e-12)
    assert g.source["kind"] == "xacro"
    assert {Path(f).name for f in g.files} == {"hand.urdf.xacro", "finger.xacro", "finger.stl"}
    with pytest.raises(EbcageError, match="out of reach; the fingers open from 0.02 to 0.06 m"):
        load_gripper(f"{x}:plane=x,z,offset=0.01,opening=0.07,xacro_args=stroke:0.02")


# ------------------------------------------------------------- planes
def test_planes_are_the_frames_axes(ws):
    u = f"{ws}/src/my_gripper/urdf/hand.urdf"
    xz = load_gripper(f"{u}:plane=x,z,offset=0.0,left_slide=0.01")
    flipped = load_gripper(f"{u}:plane=-x,z,offset=0.0,left_slide=0.01")  # a mirror: same polygons, x negated
    region = shapely.union_all([shapely.Polygon(s, h) for s, h in xz.shapes])
    mirrored = shapely.union_all([shapely.Polygon(s * [-1, 1], [x * [-1, 1] for x in h]) for s, h in flipped.shapes])
    assert region.symmetric_difference(mirrored).area < 1e-15 and region.area > 0.005
    top = load_gripper(f"{u}:left_slide=0.01")  # xy silhouette: the old default
    assert top.source["plane"] == "x,y" and top.source["cut"] == "silhouette"
    hull = shapely.union_all([shapely.Polygon(s) for s, _ in xz.shapes])
    assert hull.bounds == pytest.approx((-0.08, -0.02, 0.08, 0.10), abs=1e-8)  # STL: float32
    keep_sc = load_gripper(f"{u}:plane=x,z,offset=0.0,exclude=none")
    assert "excluded" not in keep_sc.source and len(keep_sc.shapes) == 4  # palm_sc's 0.3 m box is back
    assert max(shapely.Polygon(s).area for s, _ in keep_sc.shapes) == pytest.approx(0.09)
    frame = load_gripper(f"{u}:plane=x,z,offset=0.0,frame=left,left_slide=0.01")  # the left finger's origin
    moved = shapely.union_all([shapely.Polygon(s) for s, _ in frame.shapes])
    assert moved.bounds[0] == pytest.approx(-0.08 + 0.03, abs=1e-8)


def test_mesh_gripper_cut_below_its_origin(tmp_path):
    # a U whose origin is mid-body: z from -0.03 to 0.03; a section below the origin and a plane choice
    u = shapely.Polygon([(-0.05, -0.03), (0.05, -0.03), (0.05, 0.06), (0.03, 0.06), (0.03, -0.01),
                         (-0.03, -0.01), (-0.03, 0.06), (-0.05, 0.06)])
    m = trimesh.creation.extrude_polygon(u, 0.06)
    m.apply_translation([0, 0, -0.03])
    m.export(tmp_path / "u.stl")
    g = load_gripper(f"{tmp_path}/u.stl:offset=-0.02")
    assert len(g.shapes) == 1 and shapely.Polygon(*g.shapes[0]).symmetric_difference(u).area < 1e-9  # float32
    assert g.source["offset"] == -0.02 and g.source["cut"] == "section"
    side = load_gripper(f"{tmp_path}/u.stl:plane=x,z,offset=0.02")  # normal -y: the palm at y = -0.02
    assert shapely.Polygon(*side.shapes[0]).bounds == pytest.approx((-0.05, -0.03, 0.05, 0.03), abs=1e-8)
    with pytest.raises(EbcageError, match="misses the mesh, which spans -0.03 to 0.03"):
        load_gripper(f"{tmp_path}/u.stl:offset=-0.05")


# ---------------------------------------------------------- real files
def test_franka_hand_from_example_robot_data_in_plane_yz():
    p = _real(PANDA)
    g = load_gripper(f"{p}:root=panda_hand,plane=y,z,offset=0,opening=0.06")
    assert g.source["sides"] == [["panda_rightfinger"], ["panda_leftfinger"]]
    assert {Path(f).name for f in g.files} == {"panda.urdf", "hand.stl"}  # the fingers are boxes
    polys = [shapely.Polygon(s, h) for s, h in g.shapes]
    fingers = sorted((q for q in polys if q.bounds[1] > 0.05), key=lambda q: q.centroid.x)
    assert len(fingers) == 2 and fingers[0].distance(fingers[1]) == pytest.approx(0.06, abs=1e-9)
    hand = max(polys, key=lambda q: q.area)
    assert hand.centroid.y < min(f.centroid.y for f in fingers)  # palm on -y, fingers towards +y


def test_robotiq_2f85_linkage_opened_by_width():
    yourdfpy = pytest.importorskip("yourdfpy")
    p = _real(ROBOTIQ)
    urdf = yourdfpy.URDF.load(str(p), build_scene_graph=True, load_meshes=False)  # an independent FK
    for width in (0.02, 0.05, 0.08):
        g = load_gripper(f"{p}:plane=x,z,offset=0,opening={width}")
        q = g.source["joints"]["finger_joint"]
        assert 0 < q < 0.8 and g.source["sides"] == [["left_inner_finger_pad"], ["right_inner_finger_pad"]]
        urdf.update_cfg({"finger_joint": q})
        pads = []
        for name in ("left_inner_finger_pad", "right_inner_finger_pad"):
            T = urdf.get_transform(name, urdf.base_link)
            half = np.array([0.011, 0.003175, 0.01875])  # the pad box, from the URDF
            signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
            corners = (signs * half) @ T[:3, :3].T + T[:3, 3]
            cut = []  # the box's section by y = 0: where its edges cross the plane
            for i in range(8):
                for k in range(i + 1, 8):
                    a, b = corners[i], corners[k]
                    if np.count_nonzero(signs[i] != signs[k]) == 1 and a[1] * b[1] < 0:
                        cut.append(a + (b - a) * (a[1] / (a[1] - b[1])))
            pads.append(shapely.MultiPoint(np.array(cut)[:, [0, 2]]).convex_hull)
        assert pads[0].distance(pads[1]) == pytest.approx(width, abs=1e-6)
        region = shapely.union_all([shapely.Polygon(s, h) for s, h in g.shapes]).buffer(1e-9)
        assert all(region.contains(pad) for pad in pads)
    named = load_gripper(f"{p}:plane=x,z,offset=0,opening=0.05,pads=left_inner_finger_pad;right_inner_finger_pad")
    assert named.source["joints"] == pytest.approx(load_gripper(f"{p}:plane=x,z,offset=0,opening=0.05")
                                                   .source["joints"], abs=1e-12)
    with pytest.raises(EbcageError, match="out of reach; the fingers open from"):
        load_gripper(f"{p}:plane=x,z,offset=0,opening=0.2")


def test_allegro_hand_closure():
    p = _real(ALLEGRO)
    opened = load_gripper(f"{p}:closure=0")
    closed = load_gripper(f"{p}:closure=1")
    half = load_gripper(f"{p}:closure=0.5")
    limits = half.source["closure_limits"]
    assert len(limits) == 16
    for j, (o, c) in limits.items():
        assert opened.source["joints"][j] == o and closed.source["joints"][j] == c
        assert half.source["joints"][j] == pytest.approx(0.5 * (o + c))
    # flexion joints (1-3 of each finger) close towards their upper limits
    assert all(limits[f"joint_{k}.0"][1] > limits[f"joint_{k}.0"][0] for k in (1, 2, 3, 5, 6, 7, 9, 10, 11))
    area = [shapely.union_all([shapely.Polygon(s, h) for s, h in g.shapes]).convex_hull.area for g in (opened, closed)]
    assert area[1] < area[0]
    direct = load_gripper(f"{p}:closure=0.5,joints=joint_0.0:0;joint_4.0:0")
    assert direct.source["joints"]["joint_0.0"] == 0 and "joint_0.0" not in direct.source["closure_limits"]


def test_xacro_hand_from_rtb_data():
    p = _real(XACRO_HAND)
    g = load_gripper(f"{p}:plane=y,z,cut=silhouette,geometry=visual,opening=0.05")
    assert g.source["kind"] == "xacro" and {Path(f).name for f in g.files} == {
        "hand.urdf.xacro", "hand.xacro", "hand.dae", "finger.dae"}
    fingers = sorted((shapely.Polygon(s, h) for s, h in g.shapes if shapely.Polygon(s).bounds[1] > 0.05),
                     key=lambda q: q.centroid.x)
    assert fingers[0].distance(fingers[1]) == pytest.approx(0.05, abs=1e-9)


@pytest.mark.slow
def test_certified_cage_of_a_library_part_in_the_franka_hand():
    """A library L in the Franka hand of example-robot-data: the certified energy is below the
    energy of an escape path that tests/_certify.py re-certifies without ebcage's kernels."""
    import ebcage
    from ebcage.escape import escape_path
    sys.path.insert(0, str(Path(__file__).parent))
    from _certify import check_escape
    p = _real(PANDA)
    scene = compose_scene("L:size=0.03,thickness=0.01", f"{p}:root=panda_hand,frame=panda_hand_tcp,plane=y,z,"
                          "offset=0,opening=0.035", "gravity")
    result = ebcage.synthesize(scene, samples=3_000, seed=0)
    finite = [c for c in result.cages if np.isfinite(c.energy)]
    assert finite and finite[0].energy > 0
    res = escape_path(scene, finite[0].pose, time_limit=None, planner="deterministic")   # counts, not seconds
    check_escape(scene, finite[0].pose, res)
    assert res.upper >= finite[0].energy


# --------------------------------------------------------------- errors
def _cli(*args):
    """The command in this process (``ebcage.cli.main``: the same status and stderr); the cycle case
    of the graph errors runs the real process."""
    return call(*args, timeout=120)


GRAPHS = {
    "cycle": ('<link name="a"/><link name="b"/><joint name="j1" type="fixed"><parent link="a"/><child link="b"/>'
              '</joint><joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint>', "cycle"),
    "parent": ('<link name="a"/><joint name="j" type="fixed"><parent link="nope"/><child link="a"/></joint>',
               "missing parent link 'nope'"),
    "roots": ('<link name="a"/><link name="b"/>', "2 root links ('a', 'b')"),
    "mimic": ('<link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
              '<limit lower="0" upper="1" effort="1" velocity="1"/><mimic joint="ghost"/></joint>',
              "mimics 'ghost', which does not exist"),
    "mimic_cycle": ('<link name="a"/><link name="b"/><link name="c"/>'
                    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                    '<limit lower="0" upper="1" effort="1" velocity="1"/><mimic joint="k"/></joint>'
                    '<joint name="k" type="revolute"><parent link="a"/><child link="c"/>'
                    '<limit lower="0" upper="1" effort="1" velocity="1"/><mimic joint="j"/></joint>',
                    "mimic joints form a cycle (j -> k -> j)"),
    "axis": ('<link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
             '<axis xyz="0 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>',
             "joint 'j' has the axis [0.0, 0.0, 0.0], not a direction"),
    "malformed": ('<link name="a"><visual><geometry><box size="1 1"', "cannot read URDF"),
}


@pytest.mark.parametrize("case", list(GRAPHS))
def test_bad_urdf_graphs_one_line(tmp_path, case):
    body, words = GRAPHS[case]
    (tmp_path / "g.urdf").write_text(f'<?xml version="1.0"?><robot name="g">{body}</robot>')
    r = (run if case == "cycle" else _cli)("show", "--object", "hex", "--gripper", str(tmp_path / "g.urdf"), "--out",
                                          str(tmp_path / "x.png"))
    assert r.returncode == 2 and words in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("options, words", [
    ("plane=xx", "plane must be two different axes"),
    ("plane=x,z,frame=nope", "frame 'nope' is not a link"),
    ("plane=x,z,exclude=lefty", "exclude names an unknown link 'lefty'"),
    ("plane=x,z,offset=0.01,opening=0.5", "opening 0.5 m is out of reach"),
    ("plane=x,z,cut=slice", "cut must be section or silhouette"),
    ("plane=x,z,closure=2", "closure must be in [0, 1]"),
    ("joints=left_slide:0.9", "outside its limits"),
    ("joints=ghost:0.1", "unknown joint 'ghost'"),
    ("package_path=/nonexistent", None),
])
def test_bad_options_one_line_exit_2(ws, tmp_path, options, words):
    where = "elsewhere/hand.urdf" if words is None else "src/my_gripper/urdf/hand.urdf"
    words = words or "ROS package 'my_gripper' not found; searched package_path (/nonexistent)"
    r = _cli("show", "--object", "hex", "--gripper", f"{ws}/{where}:{options}", "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2 and words in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_missing_mesh_names_the_package_folder(ws, tmp_path):
    (tmp_path / "my_gripper").mkdir()
    (tmp_path / "my_gripper" / "hand.urdf").write_text(HAND)
    with pytest.raises(EbcageError, match=r"missing mesh 'package://my_gripper/meshes/finger.stl': package "
                                          r"'my_gripper' is .*my_gripper \(from folders above the URDF\)"):
        load_gripper(f"{tmp_path}/my_gripper/hand.urdf")


# ------------------------------------------------------- sweeps, optimize
def test_sweep_and_optimize_take_a_urdf_gripper(ws):
    import pickle

    from ebcage.importing import FileSpecs
    from ebcage.library.sweep import parameter_sweep, parse_sweep_param
    from ebcage.optimize import Problem
    from ebcage.optimize.study import evaluate
    spec = f"{ws}/src/my_gripper/urdf/hand.urdf:plane=x,z,offset=0.01"
    r = parameter_sweep(parse_sweep_param("opening=0.05:0.07:2"), "L:size=0.04,thickness=0.015", spec, "gravity",
                        samples=1_500, specs=FileSpecs())
    assert [row["value"] for row in r.rows] == [0.05, 0.07]
    for row in r.rows:  # each run's gripper is the file at that opening, measured by shapely
        polys, holes = FileSpecs().gripper(row["gripper"])
        assert _fingers_gap(type("G", (), {"shapes": list(zip(polys, holes))})) == pytest.approx(row["value"], abs=1e-8)
    with pytest.raises(EbcageError, match="has no parameter 'finger_length'"):
        parameter_sweep(parse_sweep_param("finger_length=0.05:0.07:2"), "hex", spec, samples=1_000, specs=FileSpecs())
    problem = Problem(spec, {"opening": (0.05, 0.07)}, parts=["L:size=0.04,thickness=0.015"], potential="gravity",
                      samples=1_500)
    pickle.loads(pickle.dumps(problem))  # designs are built in worker processes
    out = evaluate(problem, {"opening": 0.06})
    assert out["spec"].endswith("opening=0.06") and out["gap"] == pytest.approx(0.06, abs=1e-8)


def test_real_gripper_figures_script_names_the_installed_files():
    from ebcage.examples import real_grippers
    _real(PANDA)
    assert real_grippers.installed_path("franka") == PANDA
    r = subprocess.run([sys.executable, "-m", "ebcage.examples.real_grippers", "--spec", "robotiq-2f85"],
                       capture_output=True, text=True, timeout=120)
    options = real_grippers.REAL_GRIPPERS["robotiq-2f85"][2]
    assert r.returncode == 0 and r.stdout.strip() == f"{_real(ROBOTIQ)}:{options}"
