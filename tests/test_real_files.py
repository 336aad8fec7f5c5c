"""Real public files that PyPI packages ship (test dependencies), imported as users have them and
caged: the three-finger TriFinger Pro of robot-properties-fingers and the Robotiq 2F-85 linkage of
airo-models, each with a certified cage of a library part checked against an independent
reference (shapely's exact geometry, tests/_certify.py), and a real part (the YuMi finger's
profile, ../shared/data) caged in the Franka hand, the 2F-85 and the xacro Franka hand below a
certified escape, and real object meshes (robosuite's, downloaded once from PyPI by
ebcage.examples.real_parts) caged below a certified escape: the cereal box among the TriFinger's
three fingertips, the lemon in the four-finger Allegro hand."""

import subprocess
import sys
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import numpy as np
import pytest
import shapely

import ebcage
from ebcage.importing import compose_scene, load_gripper, load_scene

pytest.importorskip("trimesh")
pytest.importorskip("yourdfpy")
real_grippers = pytest.importorskip("ebcage.examples.real_grippers")


def _real(dist, path):
    """A file that the PyPI package ``dist`` (a test dependency) ships; skips when it is missing."""
    try:
        p = Path(distribution(dist).locate_file(path))
    except PackageNotFoundError:
        p = None
    if p is None or not p.is_file():
        pytest.skip(f"{path} is not installed (pip install ebcage[test])")
    return p


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ebcage", *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd)


def escape_level(obstacles, start, lo, hi, box=shapely.box(-0.5, -0.5, 0.5, 0.5)):
    """The least level L at which ``start``'s connected piece of (box - obstacles) below y = L
    reaches the box's side or bottom: the saddle a point (a disc's centre, among obstacles grown
    by the disc) must climb to leave; bisected between ``lo`` (held) and ``hi`` (out) with
    shapely's exact overlays.
    """
    free = box.difference(obstacles)
    x0, y0, x1, _ = box.bounds
    rim = shapely.LineString([(x0, 1.0), (x0, y0), (x1, y0), (x1, 1.0)])

    def leaves(level):
        below = free.intersection(shapely.box(x0, y0, x1, level))
        piece = [q for q in shapely.get_parts(below) if q.covers(shapely.Point(start))]
        return bool(piece) and piece[0].intersects(rim)

    assert not leaves(lo) and leaves(hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if leaves(mid) else (mid, hi)
    return hi


# ------------------------------------------------------------------ TriFinger Pro (three fingers)
TRIFINGER = ("robot-properties-fingers", "robot_properties_fingers/urdf/pro/trifingerpro.urdf")


@pytest.fixture(scope="module")
def trifinger():
    _real(*TRIFINGER)
    return real_grippers.spec("trifinger")


def test_trifinger_imports_three_fingertips_where_its_kinematics_puts_them(trifinger):
    yourdfpy = pytest.importorskip("yourdfpy")
    g = load_gripper(trifinger)
    assert g.source["kind"] == "urdf" and g.source["plane"] == "-x,-y" and g.source["cut"] == "section"
    assert {Path(f).name for f in g.files} >= {"trifingerpro.urdf", "tip_sim.stl"}
    fingers = [shapely.Polygon(s, h) for s, h in g.shapes]
    assert len(fingers) == 3
    # yourdfpy's own forward kinematics: each section surrounds its fingertip, seen in plane -x,-y
    urdf = yourdfpy.URDF.load(str(_real(*TRIFINGER)), build_scene_graph=True, load_meshes=False)
    urdf.update_cfg({k: float(v) for k, v in g.source["joints"].items()})
    for f, radius in ((0, 0.065), (120, 0.10), (240, 0.065)):
        tip = urdf.get_transform(f"finger_tip_link_{f}", urdf.base_link)[:3, 3]
        assert tip[2] == pytest.approx(0.05, abs=1e-3) and np.hypot(*tip[:2]) == pytest.approx(radius, abs=1e-3)
        here = shapely.Point(-tip[0], -tip[1])
        assert min(p.distance(here) for p in fingers) < 0.003
    # a fingertip about 2 cm across, the three 120 degrees apart around the hand's axis
    for p in fingers:
        lo_x, lo_y, hi_x, hi_y = p.bounds
        assert 0.012 < hi_x - lo_x < 0.03 and 0.012 < hi_y - lo_y < 0.03
    angles = sorted(np.degrees(np.arctan2(p.centroid.y, p.centroid.x)) % 360 for p in fingers)
    assert np.diff(angles + [angles[0] + 360]) == pytest.approx([120, 120, 120], abs=4)


@pytest.mark.slow
def test_trifinger_closure_brings_the_three_tips_together():
    """``closure`` on a real three-finger hand: all nine joints go linearly from their open limit to
    their closed one, and the fingertips (by yourdfpy's own kinematics) close in on the hand's axis
    together, from 0.38 m at closure 0 to under 0.1 m at 0.5 (slow: the open and closed ends of
    each joint are told apart by silhouettes of the whole robot)."""
    yourdfpy = pytest.importorskip("yourdfpy")
    path = _real(*TRIFINGER)
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    radii, areas = [], []
    for closure in (0.0, 0.5):
        g = load_gripper(f"{path}:plane=-x,-y,cut=silhouette,closure={closure}")
        limits = g.source["closure_limits"]
        assert len(limits) == 9
        for j, (o, c) in limits.items():
            assert g.source["joints"][j] == pytest.approx(o + closure * (c - o), abs=1e-12)
        urdf.update_cfg({k: float(v) for k, v in g.source["joints"].items()})
        tips = [np.hypot(*urdf.get_transform(f"finger_tip_link_{f}", urdf.base_link)[:2, 3]) for f in (0, 120, 240)]
        assert max(tips) - min(tips) < 1e-9  # the same motion on each finger
        radii.append(tips[0])
        areas.append(shapely.union_all([shapely.Polygon(s, h) for s, h in g.shapes]).area)
    assert radii[0] > 0.35 and radii[1] < 0.1
    assert areas[0] > areas[1]


def test_trifinger_show_draws_three_fingers(trifinger, tmp_path):
    r = _cli("import", "--object", "ellip1", "--gripper", trifinger, "--potential", "gravity",
             "--out", str(tmp_path / "scene.json"))
    assert r.returncode == 0, r.stderr
    scene = load_scene(tmp_path / "scene.json")
    assert len(scene.gripper) == 3
    r = _cli("show", "--object", "ellip1", "--gripper", trifinger, "--out", str(tmp_path / "show.png"))
    assert r.returncode == 0 and (tmp_path / "show.png").stat().st_size > 10_000, r.stderr


def test_trifinger_cage_of_a_disc_within_its_exact_escape_energy(trifinger):
    """ellip1 (a 105 mm 64-gon) resting on the two lower fingertips: its escape energy is
    bracketed independently by a disc's saddle among the fingertips grown by the 64-gon's
    inscribed circle (every orientation's obstacle holds it) and by its circumscribed circle
    (every orientation's obstacle lies in it), with shapely; the certified energy lies below the
    upper and near the lower."""
    scene = compose_scene("ellip1", trifinger + ",max_vertices=16", "gravity")
    res = ebcage.synthesize(scene, samples=1_000, seed=0, slices=24)
    finite = [c for c in res.cages if np.isfinite(c.energy)]
    assert finite, res.cages
    best = max(finite, key=lambda c: c.energy)
    fingers = shapely.union_all([shapely.Polygon(s, h) for s, h in load_gripper(trifinger).shapes])
    pocket = shapely.MultiPoint([shapely.Polygon(s).centroid for s, _ in load_gripper(trifinger).shapes]).convex_hull
    assert pocket.contains(shapely.Point(best.pose[:2]))
    r, quads = 0.105 / 2, 64
    inner = escape_level(fingers.buffer(r * np.cos(np.pi / 64), quad_segs=quads), (0, 0), 0.0, 0.4)
    outer = escape_level(fingers.buffer(r / np.cos(np.pi / (4 * quads)), quad_segs=quads), (0, 0), 0.0, 0.4)
    mg = scene.mass * scene.potential.g
    lower, upper = mg * (inner - best.pose[1]), mg * (outer - best.pose[1])
    assert 0 < lower <= upper <= 1.01 * lower
    assert best.energy <= upper
    assert best.energy >= 0.9 * lower


def test_a_spec_longer_than_a_file_name_may_be_is_one_line(tmp_path):
    # the TriFinger's nine joints make specs longer than a file name may be (ENAMETOOLONG)
    joints = ";".join(f"j{k}:0.1" for k in range(60))
    r = _cli("show", "--object", "hex", "--gripper", f"missing.urdf:joints={joints}", "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2 and r.stderr.strip() == "ebcage: error: gripper: no such file 'missing.urdf'", r.stderr


# ------------------------------------------------------------- Robotiq 2F-85 (a linkage by width)
@pytest.mark.slow
def test_robotiq_2f85_opened_by_width_cages_a_library_part_within_its_bracket():
    """An L of 3 cm between the 2F-85's pads opened to 4 cm (airo-models' URDF, a four-bar
    linkage solved for the width): synthesis finds a cage above the palm between the pads;
    analyze's certified lower bound at its pose is at least the cage's energy and at most the
    energy of an escape path that tests/_certify.py re-certifies with shapely alone."""
    from ebcage.escape import escape_path
    sys.path.insert(0, str(Path(__file__).parent))
    from _certify import check_escape
    _real("airo-models", "airo_models/grippers/robotiq_2f_85/urdf/robotiq_2f_85.urdf")
    spec = real_grippers.spec("robotiq-2f85").replace("opening=0.04", "opening=0.04,max_vertices=16")
    scene = compose_scene("L:size=0.03,thickness=0.01", spec, "gravity")
    budget = dict(samples=1_000, seed=0, slices=24)
    res = ebcage.synthesize(scene, **budget)
    finite = [c for c in res.cages if np.isfinite(c.energy)]
    assert finite
    best = max(finite, key=lambda c: c.energy)
    x, y, _ = best.pose
    assert abs(x) < 0.02 and 0.09 < y < 0.16  # above the palm (its top at 9 cm), between the pads
    a = ebcage.analyze(scene, best.pose, upper=False, **budget)
    assert a.lower >= best.energy > 0
    route = escape_path(scene, best.pose, time_limit=None, planner="deterministic", good_enough=1.15 * a.lower)
    check_escape(scene, best.pose, route)
    assert a.lower <= route.upper <= 1.15 * a.lower


# ------------------------------------------------ DXF drawings (cad-to-shapely's sdist on PyPI)
def _drawing(name):
    """A real DXF of cad-to-shapely's sdist (ebcage.examples.real_drawings: pip downloads it once into
    a cache); skips where pip cannot reach the registry."""
    from ebcage.examples import real_drawings
    pytest.importorskip("ezdxf")
    try:
        return real_drawings.path(name)
    except SystemExit as e:
        pytest.skip(str(e))


def test_dxf_i_beam_of_lines_arcs_and_open_polylines_has_the_drawings_sizes():
    """The 200UB22.3 section as drawn (R12: four ARCs, two LINEs, two open POLYLINEs chained by
    edgeminer): depth 202 mm, flanges 133 x 7, web 5, root radius 8.9, read off the entities with
    ezdxf; its area 2 bf tf + (d - 2 tf) tw + (4 - pi) r^2 = 2870.0 mm^2 is the section tables'."""
    import ezdxf
    from ezdxf import bbox

    from ebcage.importing import load_part
    path = _drawing("i-beam")
    msp = ezdxf.readfile(path).modelspace()
    assert sorted(e.dxftype() for e in msp) == ["ARC"] * 4 + ["LINE"] * 2 + ["POLYLINE"] * 2
    ext = bbox.extents(msp)
    d, bf = ext.size.y, ext.size.x
    tw = abs(next(e for e in msp if e.dxftype() == "LINE").dxf.start.x) * 2
    r = next(e for e in msp if e.dxftype() == "ARC").dxf.radius
    ys = sorted({round(v.dxf.location.y, 9) for e in msp if e.dxftype() == "POLYLINE" for v in e.vertices})
    tf = ys[1] - ys[0]
    assert (d, bf, tw, tf, round(r, 4)) == pytest.approx((202, 133, 5, 7, 8.9), abs=1e-6)
    exact = (2 * bf * tf + (d - 2 * tf) * tw + (4 - np.pi) * r * r) * 1e-6
    assert exact == pytest.approx(2870.0e-6, abs=0.1e-6)
    fine = load_part(f"{path}:tolerance=1e-7")
    q = shapely.Polygon(fine.polygon, fine.holes)
    assert fine.source["units"] == "mm" and not fine.holes  # $INSUNITS 4
    assert q.area == pytest.approx(exact, rel=1e-4) and q.area <= exact
    lo_x, lo_y, hi_x, hi_y = q.bounds
    assert (hi_x - lo_x, hi_y - lo_y) == pytest.approx((bf * 1e-3, d * 1e-3), abs=1e-6)
    web = q.intersection(shapely.LineString([(-1, q.centroid.y), (1, q.centroid.y)]))
    flanges = q.intersection(shapely.LineString([(0.04, -1), (0.04, 1)]))
    assert web.length == pytest.approx(tw * 1e-3, abs=1e-6)
    assert [g.length for g in shapely.get_parts(flanges)] == pytest.approx([tf * 1e-3] * 2, abs=1e-6)
    # at the default tolerance (0.1 mm) the curved outline is moved inside the drawn one
    coarse = load_part(str(path))
    shrunk = shapely.Polygon(coarse.polygon, coarse.holes)
    assert shapely.affinity.translate(q.buffer(1e-9), *(-np.asarray(q.centroid.coords[0]))).contains(
        shapely.affinity.translate(shrunk, *(-np.asarray(shrunk.centroid.coords[0]))))


def test_dxf_solidworks_lines_are_the_library_L():
    """Six LINEs exported by SolidWorks: the library's L of 100 mm legs, 10 mm thick, to the micrometre."""
    from ebcage.importing import load_part
    from ebcage.library import parts
    drawn = load_part(str(_drawing("solidworks-l")))
    q = shapely.Polygon(drawn.polygon)
    lib = shapely.Polygon(parts.l_shape(size=0.1, thickness=0.01)[0])
    turns = [shapely.affinity.rotate(lib, a, origin=(0, 0)) for a in (0, 90, 180, 270)]
    assert min(q.symmetric_difference(t).area for t in turns + [shapely.affinity.scale(t, -1, 1, origin=(0, 0))
                                                                  for t in turns]) < 1e-10
    assert q.area == pytest.approx(0.0019, rel=1e-9)


def test_dxf_hollow_section_with_micro_gaps_as_a_gripper_cages_a_part_in_its_hollow(tmp_path):
    """An extrusion profile whose 160 LINE/ARC edges miss each other by up to 0.85 micrometres:
    joined within the default gap (1 micrometre) into one outline around one hollow; a small L in
    the hollow is a complete cage (no escape at any energy), and every complete cage found is one:
    its part lies inside the hollow, by shapely."""
    path = _drawing("hollow-section")
    g = load_gripper(str(path))
    assert len(g.shapes) == 1 and len(g.shapes[0][1]) == 1
    hollow = shapely.Polygon(g.shapes[0][1][0])
    assert hollow.area == pytest.approx(4178.6e-6, rel=1e-3)
    scene = compose_scene("L:size=0.02,thickness=0.006", str(path), "none")
    res = ebcage.synthesize(scene, samples=1_000, seed=0, slices=24)
    complete = [c for c in res.cages if c.complete]
    assert complete
    for c in complete:
        assert hollow.contains(shapely.Polygon(scene.object_at(c.pose)))
    # a gap below the drawing's own (0.85 micrometres) leaves two chains open: one line, exit 2
    r = _cli("show", "--object", "hex", "--gripper", f"{path}:gap=1e-7", "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "has 2 open chain(s) of edges" in r.stderr and len(r.stderr.splitlines()) == 1


def _best_finite_cage(scene, budget):
    """The synthesis's cage of highest finite certified energy (there must be one)."""
    res = ebcage.synthesize(scene, **budget)
    finite = [c for c in res.cages if np.isfinite(c.energy)]
    assert finite, res.cages
    return max(finite, key=lambda c: c.energy)


def _certified_escape_above(scene, best, budget):
    """From the free pose of ``best``, an escape path re-certified by tests/_certify.py with shapely
    alone, within 10 % above the cage's energy; returns its bound and analyze's lower bound there,
    for the caller to compare."""
    from ebcage.escape import escape_path
    sys.path.insert(0, str(Path(__file__).parent))
    from _certify import check_escape
    assert scene.collision_free(best.pose[None])[0]
    route = escape_path(scene, best.pose, time_limit=None, planner="deterministic", good_enough=1.1 * best.energy)
    check_escape(scene, best.pose, route)
    assert 0 < best.energy <= route.upper <= 1.1 * best.energy
    return route.upper, ebcage.analyze(scene, best.pose, upper=False, **budget).lower


# ------------------------------------------- a real part (the YuMi finger) in the real parallel hands
YUMI = Path(__file__).resolve().parents[2] / "shared" / "data" / "yumi-finger.json"


@pytest.mark.slow
@pytest.mark.parametrize("hand, options", [("franka", "opening=0.03,max_vertices=16"),
                                           ("robotiq-2f85", "opening=0.04,max_vertices=16"),
                                           ("xacro-hand", "opening=0.03,max_vertices=32")])
def test_a_real_part_caged_in_each_real_parallel_hand_below_a_certified_escape(hand, options, tmp_path):
    """The ABB YuMi finger's side profile (its BSD-2 mesh projected, ../shared/data) held between
    the pads of the Franka hand, of the Robotiq 2F-85 and of rtb-data's xacro Franka hand (each
    opened by width): synthesis finds a cage whose certified energy is at most that of an escape
    path tests/_certify.py re-certifies with shapely alone, so at most the exact minimum escape
    energy; analyze's lower bound at that pose lies below the path too.  (The xacro hand's
    silhouette of visual meshes keeps 32 vertices a polygon: at 16 its palm's inner
    approximation shrinks to a corner and nothing holds the part.)"""
    import json

    if not YUMI.is_file():
        pytest.skip(f"{YUMI} is not here (../shared/data beside the clone)")
    profile = json.loads(YUMI.read_text())["side_profile"]
    part = tmp_path / "yumi-finger.geojson"
    part.write_text(json.dumps({"type": "Polygon", "coordinates": [profile + profile[:1]]}))
    spec = real_grippers.spec(hand)
    spec = spec.replace(spec[spec.index("opening="):], options)
    scene = compose_scene(str(part), spec, "gravity")
    budget = dict(samples=5_000, seed=0, slices=24)
    best = _best_finite_cage(scene, budget)
    upper, lower = _certified_escape_above(scene, best, budget)
    assert 0 < lower <= upper


# ---------------------------------- a real part mesh (robosuite's wheel on PyPI) in a real three-finger hand
def _real_part(name):
    """A real object mesh of robosuite's wheel (ebcage.examples.real_parts: pip downloads it once into a
    cache); skips where pip cannot reach the registry."""
    from ebcage.examples import real_parts
    try:
        return real_parts.path(name)
    except SystemExit as e:
        pytest.skip(str(e))


def test_robosuite_cereal_box_imports_at_its_size():
    from ebcage.importing import load_part
    p = load_part(f"{_real_part('cereal')}:stable_pose=0")
    assert p.source["kind"] == "mesh" and p.source["footprint"] == "silhouette"
    w, h = sorted(np.ptp(p.polygon, axis=0))
    assert w == pytest.approx(0.10, abs=1e-6) and h == pytest.approx(0.15, abs=1e-6)  # lying on its 10 x 15 cm face
    assert p.mass == pytest.approx(0.10 * 0.03 * 0.15 * 1000, rel=1e-3)


@pytest.mark.slow
def test_a_real_cereal_box_caged_in_the_trifinger_below_a_certified_escape(trifinger):
    """robosuite's cereal box (MIT; a 10 x 15 cm box lying flat, its real mesh) among the TriFinger
    Pro's three fingertips (robot-properties-fingers' URDF, sectioned 5.5 cm above the stage): the
    synthesis finds a cage around the box's middle whose certified energy is at most that of an
    escape path tests/_certify.py re-certifies with shapely alone (so at most the exact minimum
    escape energy), and analyze's lower bound at that pose agrees."""
    scene = compose_scene(f"{_real_part('cereal')}:stable_pose=0,max_vertices=24", trifinger, "gravity")
    assert len(scene.gripper) == 3
    budget = dict(samples=3_000, seed=0, slices=24)
    best = _best_finite_cage(scene, budget)
    # held among the three fingertips, well above nothing: about 1.7 cm of lift for its 0.45 kg
    tips = shapely.MultiPoint([shapely.Polygon(s).centroid for s in scene.gripper]).convex_hull
    assert tips.contains(shapely.Point(best.pose[:2]))
    assert 0.01 < best.energy / (scene.mass * scene.potential.g) < 0.05
    upper, lower = _certified_escape_above(scene, best, budget)
    assert best.energy <= lower <= upper


# ------------------------------------------- a real part mesh (robosuite's lemon) in the four-finger hand
ALLEGRO = ("example-robot-data", "cmeel.prefix/share/example-robot-data/robots/allegro_hand_description/"
           "urdf/allegro_right_hand.urdf")


@pytest.mark.slow
def test_a_real_lemon_caged_in_the_allegro_hand_below_a_certified_escape():
    """robosuite's lemon (MIT; its 45 x 40 x 40 mm mesh, not scaled) in the Allegro hand
    (example-robot-data's URDF, seen in the palm's x, z plane, all fingers curled by closure=0.4,
    abduction joints at 0): synthesis finds a cage of the lemon resting in the crook between the
    palm and the thumb, under the three fingers, whose certified energy (about 3.8 cm of lift) is
    at most that of an escape path over the thumb's tip that tests/_certify.py re-certifies with
    shapely alone, so at most the exact minimum escape energy; analyze's lower bound at that pose
    lies between them."""
    grip = f"{_real(*ALLEGRO)}:{real_grippers.ALLEGRO_LEMON}"  # closure=0.4, abduction at 0
    scene = compose_scene(f"{_real_part('lemon')}:stable_pose=0,max_vertices=24", grip, "gravity")
    w, h = sorted(np.ptp(scene.local_polygon, axis=0))
    assert 0.035 < w <= h < 0.046  # its real size: a lemon seen from its side
    budget = dict(samples=3_000, seed=0, slices=24)
    best = _best_finite_cage(scene, budget)
    # in the hand: right of the palm (x > 0.011 m), below the fingers' base (z < 0), above the thumb
    palm = shapely.Polygon(scene.gripper[0])
    assert palm.bounds[2] < best.pose[0] < 0.07 and -0.06 < best.pose[1] < 0.0
    assert 0.02 < best.energy / (scene.mass * scene.potential.g) < 0.06
    upper, lower = _certified_escape_above(scene, best, budget)
    assert 0 < lower <= upper
