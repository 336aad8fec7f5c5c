"""The memory estimate behind --max-memory (issue 11): it covers the peak a run really reaches,
for many-vertex parts as for ordinary scenes, and a refusal names its cause (samples or
polygon size).  Peaks are measured in a child process (its VmHWM, the high-water mark of its
resident memory).
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ebcage.cli import main
from ebcage.errors import ParameterError
from ebcage.library import scenes
from ebcage.options import MemoryEstimate, check_memory, memory_estimate, polygon_vertices

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")

# The child builds the scene, notes its resident memory, synthesises, and reports its peak with
# the estimate for the run's own colliding count (what the triangulation-stage check sees).
CHILD = r"""
import json, sys
import numpy as np
import ebcage
from ebcage.geometry import regular_polygon
from ebcage.library import scenes
from ebcage.options import memory_estimate
from ebcage.scene import Scene

spec = json.loads(sys.argv[1])
cup = scenes.load("cup")
if spec["vertices"]:
    part = regular_polygon(spec["vertices"], 0.03, tuple(cup.centroid))
    if spec.get("notch"):  # one reflex vertex: a non-convex many-vertex part (a few convex pieces)
        part[0] = 0.5 * part[0] + 0.5 * np.asarray(cup.centroid)
    scene = Scene(part, cup.gripper, cup.potential, name="many-vertex part")
else:
    scene = scenes.load(spec["scene"])

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024

before = status("VmRSS")
res = ebcage.synthesize(scene, samples=spec["samples"], seed=1, threads=2, copies=spec["copies"],
                        periodic=spec["periodic"], refine=spec["refine"])
# this process's own high-water mark: ru_maxrss would also count the parent's peak, which
# Linux carries across fork and exec
peak = status("VmHWM")
est = memory_estimate(spec["samples"], res.stats["colliding"], spec["copies"], scene, spec["periodic"],
                      spec["refine"])
print(json.dumps({"before": before, "peak": peak, "base": est.base, "total": est.total,
                  "colliding": res.stats["colliding"], "vertices": est.part_vertices}))
"""


def measured(**spec):
    spec = {"vertices": 0, "scene": "cup", "copies": 2, "periodic": True, "refine": 0, **spec}
    p = subprocess.run([sys.executable, "-c", CHILD, json.dumps(spec)], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


@linux_only
@pytest.mark.slow
@pytest.mark.parametrize("spec", [
    {"vertices": 10_000, "samples": 6_000},                # a convex 10,000-gon
    {"vertices": 6_000, "samples": 8_000, "notch": True},  # non-convex: partition and inscribed piece
    {"scene": "cup", "samples": 100_000},                  # an ordinary scene at moderate samples
    {"scene": "finger", "samples": 60_000, "periodic": False},
    {"scene": "cup", "samples": 40_000, "refine": 2},     # a round rebuilds while the old complex is held
], ids=["10000-gon", "notched-6000-gon", "cup-100k", "finger-plain", "cup-refined"])
def test_estimate_covers_the_measured_peak(spec):
    m = measured(**spec)
    growth = m["peak"] - m["before"]        # what the run added to the process
    grows = m["total"] - m["base"]          # the estimate's polygons + samples parts
    assert m["total"] >= m["peak"], m
    assert grows >= growth, m
    assert grows <= 3 * growth, m           # not an absurd over-estimate either
    if spec.get("vertices"):
        assert m["vertices"] == spec["vertices"]


def test_polygon_vertices_count_holes_gripper_and_original():
    cup = scenes.load("cup")
    assert polygon_vertices(cup) == (len(cup.polygon), sum(len(g) for g in cup.gripper))
    ring = scenes.load("ring")
    part, grip = polygon_vertices(ring)
    assert part == len(ring.polygon) + sum(len(h) for h in ring.holes)
    assert grip == sum(len(g) for g in ring.gripper) + sum(len(h) for hs in ring.gripper_holes for h in hs)


def test_estimate_grows_with_samples_and_with_vertices():
    cup = scenes.load("cup")
    small, more = memory_estimate(10_000, 1_000, 2, cup), memory_estimate(20_000, 2_000, 2, cup)
    assert more.samples > small.samples and more.polygons == small.polygons
    assert memory_estimate(10_000, 1_000, 2, None).polygons == 0
    assert memory_estimate(10_000, 1_000, 2, cup, periodic=False).total > small.total
    assert memory_estimate(10_000, 1_000, 2, cup, refine=1).samples > small.samples


@pytest.mark.parametrize("estimate, cause", [
    (MemoryEstimate(base=1.5e8, polygons=3e8, samples=2e7, part_vertices=199_990, gripper_vertices=10),
     "199,990 part and 10 gripper vertices"),
    (MemoryEstimate(base=1.5e8, polygons=1e6, samples=4e8, sample_count=5_000_000), "5,000,000 samples"),
    (MemoryEstimate(base=1.5e8, polygons=0, samples=1e6), "even an empty run"),
])
def test_refusal_names_the_cause(estimate, cause):
    with pytest.raises(ParameterError, match=r"raise max_memory \(the limit in bytes\)") as e:
        check_memory(estimate, 1.4e8 if "empty" in cause else 3e8, "sampling")
    assert cause in str(e.value) and "\n" not in str(e.value) and "--max-memory" not in str(e.value)
    check_memory(estimate, estimate.total, "sampling")  # at the limit: accepted


def big_polygon_scene(tmp_path, n=100_000):
    cup = scenes.load("cup")
    d = cup.to_dict()
    t = np.linspace(0, 2 * math.pi, n, endpoint=False)
    d["object"]["polygon"] = (0.03 * np.column_stack([np.cos(t), np.sin(t)]) + cup.centroid).tolist()
    f = tmp_path / "big.json"
    f.write_text(json.dumps(d))
    return f


def test_cli_refuses_a_big_polygon_naming_its_size(tmp_path, capsys):
    scene = big_polygon_scene(tmp_path)
    out = tmp_path / "r.json"
    # 1000 samples fit easily in 0.25 GB; the 100,000-gon's pieces and indexes do not
    assert main(["synth", str(scene), "--samples", "1000", "--max-memory", "0.25", "--out", str(out),
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "100,000 part and 12 gripper vertices" in err[0], err
    assert "simplify" in err[0] and "fewer samples" not in err[0]
    assert not out.exists()


def test_cli_refuses_too_many_samples_naming_them(capsys):
    assert main(["synth", "cup", "--samples", "5000000", "--max-memory", "0.25", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "5,000,000 samples" in err[0] and "fewer samples" in err[0], err
    # the command line says its own flag and unit, not the API's (max_memory, in bytes)
    assert "raise --max-memory (GB)" in err[0] and "max_memory" not in err[0] and "bytes" not in err[0], err


def comb_gripper_scene(teeth):
    """The cup with its floor's top a comb of ``teeth`` vertices 0.2 mm apart (far finer than rho)."""
    from ebcage.scene import Scene
    cup = scenes.load("cup")
    cx, cy = cup.centroid
    xs = np.linspace(cx - 0.1, cx + 0.1, teeth)
    top = np.column_stack([xs, cy - 0.035 + 0.002 * (np.arange(teeth) % 2)])
    floor = np.vstack([[[cx - 0.1, cy - 0.06], [cx + 0.1, cy - 0.06]], top[::-1]])
    return Scene(cup.polygon, [floor, *cup.gripper[1:]], cup.potential, name="comb")


def test_reach_region_of_a_many_vertex_gripper_is_small_and_holds_the_reach():
    import shapely

    from ebcage.synthesis.sampling import _workspace, reach_region
    scene = comb_gripper_scene(800)
    region, fraction = reach_region(scene)
    # the simplified outline is grown: a few hundred vertices, not GEOS's noded offset arcs
    assert shapely.get_num_coordinates(region) < 2_000
    # every workspace point within rho of the gripper is in the region (a superset is sound)
    x0, y0, x1, y1 = _workspace(scene)
    rng = np.random.default_rng(7)
    pts = rng.uniform([x0, y0], [x1, y1], size=(20_000, 2))
    near = shapely.distance(shapely.union_all([shapely.Polygon(g) for g in scene.gripper]),
                            shapely.points(pts)) < scene.rho
    assert near.any() and shapely.intersects_xy(region, pts[near, 0], pts[near, 1]).all()
    # and not much more: the share of the workspace within 1.5 rho bounds it
    within = shapely.distance(shapely.union_all([shapely.Polygon(g) for g in scene.gripper]),
                              shapely.points(pts)) < 1.5 * scene.rho
    assert fraction <= within.mean() + 0.01


@linux_only
def test_reach_region_memory_is_linear_in_gripper_vertices():
    # GEOS's buffer of the 800-vertex comb itself peaked 230 MB above the start (quadratic)
    child = r"""
import sys
sys.path.insert(0, sys.argv[1])
from test_memory_estimate import comb_gripper_scene
from ebcage.synthesis.sampling import reach_region
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
scene = comb_gripper_scene(800)
before = status("VmRSS")
reach_region(scene)
print(status("VmHWM") - before)
"""
    p = subprocess.run([sys.executable, "-c", child, str(Path(__file__).parent)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert int(p.stdout.split()[-1]) < 20e6


def test_estimate_counts_the_planned_slabs_of_a_thin_part():
    """A long thin part's slab plan has more than the default 90 slabs (fine ones at its
    alignment angles); the synthesis's memory check counts those it will hold, and none when
    the slices are off."""
    sys.path.insert(0, str(Path(__file__).parent))
    import _scenes_quality as Q
    import ebcage
    from ebcage.slices import SliceGraph, slab_plan
    needle, _ = Q.needle_slot()
    planned = SliceGraph.slab_count(needle, 90)
    assert planned == len(slab_plan(needle, 90)) - 1 > 90
    assert SliceGraph.slab_count(needle, 0) == 0 and SliceGraph.slab_count(scenes.load("cup"), 90) == 90
    ninety = memory_estimate(1_000, 0, 2, needle, slabs=90).total
    full = memory_estimate(1_000, 0, 2, needle, slabs=planned).total
    assert full > ninety
    with pytest.raises(ParameterError, match="estimated memory"):   # fits 90 slabs, not the plan
        ebcage.synthesize(needle, samples=1_000, max_memory=0.5 * (ninety + full))
    # without the slices nothing of theirs is counted: the same limit lets the run through
    res = ebcage.synthesize(needle, samples=1_000, slices=0, max_memory=0.5 * (ninety + full))
    assert res.stats["colliding"] > 0
