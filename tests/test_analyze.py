"""Two-sided bounds for given poses (issue: escape-energy bounds)."""
import json

import numpy as np
import pytest
import shapely

import ebcage
from ebcage import Potential
from ebcage.cli import main
from ebcage.library import scenes
from ebcage.synthesis import CageComplex

H = 0.06
R_IN = 0.05 * np.cos(np.pi / 32)
REST = (0.0, R_IN, 0.0)


def cup_push(force=2.0):
    s = scenes.load("cup")
    return s.with_potential(Potential("push", direction=(0.0, 1.0), force=force)), force * H


@pytest.mark.parametrize("case", ["gravity", "push"])
def test_bounds_bracket_the_exact_escape_energy(case):
    if case == "gravity":
        scene, u_star = scenes.load("cup"), 9.81 * H
    else:  # the cup pushed along +y: the part must travel H forward against F
        scene, u_star = cup_push()
    a = ebcage.analyze(scene, REST, samples=200_000, seed=0)
    assert a.collision_free and not a.complete
    assert a.lower <= u_star * (1 + 1e-12)
    assert a.upper >= u_star * (1 - 1e-12)
    assert a.upper - a.lower <= 0.15 * u_star
    # the path starts at the pose and is collision-free along its length (exact test)
    assert np.allclose(a.path[0], REST)
    grip = shapely.union_all([shapely.Polygon(g) for g in scene.gripper])
    for q0, q1 in zip(a.path[:-1], a.path[1:]):
        for t in np.linspace(0, 1, 9):
            q = (1 - t) * q0 + t * q1
            assert shapely.Polygon(scene.object_at(q)).intersection(grip).area < 1e-12


def test_analyze_lower_bound_at_synthesised_poses_is_at_least_the_reported_energy():
    scene = scenes.load("cup")
    cc = CageComplex(scene, samples=100_000, seed=4)
    res = cc.cages()
    assert res.cages
    for c in res.cages:
        a = ebcage.analyze(scene, c.pose, upper=False, cage_complex=cc)
        assert a.lower >= c.energy * (1 - 1e-12)
        assert a.lower <= 9.81 * H


def test_analyze_pose_in_collision_and_complete_cage():
    a = ebcage.analyze(scenes.load("cup"), (0.0, 0.0, 0.0), samples=20_000)
    assert not a.collision_free and a.lower is None and a.upper is None
    ring = scenes.load("ring")
    b = ebcage.analyze(ring, (0.0, 0.0, 0.0), samples=80_000, time_limit=None)
    assert b.complete and b.upper is None
    d = b.to_dict()
    assert d["lower"] is None and d["complete"] is True and d["upper"] is None


def test_cli_analyze_writes_json_plot_and_animation(tmp_path):
    out, fig, gif = tmp_path / "a.json", tmp_path / "a.png", tmp_path / "a.gif"
    rc = main(["analyze", "cup", "--pose", "0", str(R_IN), "0", "--samples", "60000", "--quiet",
               "--out", str(out), "--plot", str(fig), "--animate", str(gif)])
    assert rc == 0
    d = json.loads(out.read_text())
    assert {"pose", "collision_free", "lower", "upper", "complete", "path", "timings"} <= set(d)
    assert d["lower"] <= 9.81 * H <= d["upper"]
    assert fig.read_bytes()[:4] == b"\x89PNG" and gif.read_bytes()[:3] == b"GIF"
    from PIL import Image
    assert Image.open(gif).n_frames == 60  # the default frames along the escape path


def test_synth_upper_bound_adds_upper_to_every_cage(tmp_path):
    out = tmp_path / "r.json"
    assert main(["synth", "cup", "--samples", "60000", "--upper-bound", "--quiet", "--out", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["cages"]
    for c in d["cages"]:
        assert c["upper"] is not None and c["energy"] <= c["upper"] and c["path_length"] >= 2


def test_disk_in_a_v_under_push_bounds_bracket_the_exact_value():
    """A 64-gon "disk" in a V pushed along the V's axis.  Over the inner tip of an arm (the arms'
    highest corner, at height L cos(alpha)) the centroid must pass at least r_in and at most r
    above it (inscribed and circumscribed disks), so u* from q0 lies in
    [F (L cos a + r_in - y0), F (L cos a + r - y0)]."""
    from ebcage.library.scenes import regular_polygon, v_block
    alpha, L, t, r, F = np.radians(40), 0.12, 0.015, 0.03, 2.0
    sides = 64
    r_in = r * np.cos(np.pi / sides)
    y0 = r / np.sin(alpha) + 1e-4  # the circumscribed disk clears both arms: collision-free
    scene = ebcage.Scene(regular_polygon(sides, r), tuple(v_block(alpha, L, t)),
                         Potential("push", direction=(0.0, 1.0), force=F), 1.0, "disk-in-v")
    lo_star, hi_star = F * (L * np.cos(alpha) + r_in - y0), F * (L * np.cos(alpha) + r - y0)
    a = ebcage.analyze(scene, (0.0, y0, 0.0), samples=200_000, seed=0)
    assert a.collision_free and a.upper is not None
    assert a.lower <= hi_star * (1 + 1e-12)
    assert a.upper >= lo_star * (1 - 1e-12)
    assert a.upper - a.lower <= 0.15 * lo_star


@pytest.mark.parametrize("complete", [False, True])
def test_an_escape_path_below_the_lower_bound_is_a_soundness_error(monkeypatch, complete):
    """The guard of analyze and add_upper_bounds: a certified path below the certified lower
    bound, or out of a complete cage, is reported as a broken promise, never returned."""
    import ebcage.analysis as analysis
    from ebcage.errors import SoundnessError
    from ebcage.escape import EscapePath
    scene = scenes.load("ring") if complete else scenes.load("cup")
    samples = 80_000 if complete else 20_000
    res = ebcage.synthesize(scene, samples=samples, seed=0)
    cage = next(c for c in res.cages if c.complete == complete)
    asked = {}

    def fake(scene, pose, **kw):
        asked.update(kw)
        return EscapePath(upper=0.5 * cage.energy if not complete else 1.0, path=np.array([pose, pose]),
                          found=True, expanded=1, seconds=0.0)
    monkeypatch.setattr(analysis, "escape_path", fake)
    with pytest.raises(SoundnessError, match="complete cage" if complete else "lower bound"):
        analysis.add_upper_bounds(res)
    assert asked["planner"] == ("lattice" if complete else "auto")  # no planner time on a complete cage
    with pytest.raises(SoundnessError):
        analysis.analyze(scene, cage.pose, samples=samples, seed=0)
