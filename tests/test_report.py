"""The report's data and files (issue 16), without a browser: the exact configuration-space
slices against the core's collision test, the diagram and levels against the run, reading
result files back (other versions, old files, reruns), the command's errors, and batch reports.
The browser checks are in test_report_browser.py."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import shapely

pytest.importorskip("plotly")
pytest.importorskip("jinja2")

from ebcage import synthesize  # noqa: E402
from ebcage._version import __version__  # noqa: E402
from ebcage.errors import SceneError  # noqa: E402
from ebcage.library import compose_scene, scenes  # noqa: E402
from ebcage.report import cspace, report_file  # noqa: E402
from ebcage.report.data import run_data  # noqa: E402
from ebcage.report.reading import read_result  # noqa: E402

DATA_RE = re.compile(r'<script type="(application/json|application/gzip\+base64)" id="ebcage-data">(.*?)</script>',
                     re.S)


def page_data(html: str) -> dict:
    kind, body = DATA_RE.search(html).groups()
    if kind != "application/json":
        import base64
        import gzip
        body = gzip.decompress(base64.b64decode(body)).decode()
    return json.loads(body.replace("<\\/", "</"))


def decode(rings, quantum):
    """The page's polygons (non-zero fill of oriented rings) as one shapely geometry."""
    shells = [np.cumsum(np.asarray(r, float).reshape(-1, 2), axis=0) * quantum for r in rings]  # delta-encoded
    geom = shapely.Polygon()
    for ring in shells:
        poly = shapely.Polygon(ring)
        area = 0.5 * np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1])
        geom = geom.union(poly) if area > 0 else geom.difference(poly)
    return geom


@pytest.fixture(scope="module")
def cup_result():
    return synthesize(scenes.load("cup"), samples=30_000, seed=3)


SCENES = {
    "cup": lambda: scenes.load("cup"),
    "ring": lambda: scenes.load("ring"),
    "L in parallel jaw": lambda: compose_scene("L", "parallel-jaw:opening=0.12", "gravity"),
    "star in four discs": lambda: compose_scene("star", "four-disc", "none"),
    "frame with a hole on a peg": lambda: _frame_on_peg(),
}


def _square(h, cx=0.0, cy=0.0):
    return np.array([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]])


def _frame_on_peg():
    from ebcage.scene import Scene
    return Scene(polygon=_square(0.05), holes=(_square(0.03),), gripper=(_square(0.01, 0.005, 0.0),), name="frame")


def test_scene_data_orients_outlines_and_holes():
    from ebcage.report.data import scene_data
    d = scene_data(_frame_on_peg())

    def area(r):
        r = np.asarray(r)
        return 0.5 * np.sum(r[:, 0] * np.roll(r[:, 1], -1) - np.roll(r[:, 0], -1) * r[:, 1])
    assert area(d["part"]) == pytest.approx(0.01) and [area(h) for h in d["part_holes"]] == [pytest.approx(-0.0036)]
    assert all(area(g) > 0 for g in d["gripper"])


@pytest.mark.parametrize("name", list(SCENES))
def test_slices_are_the_exact_collision_region(name):
    """Points of the window are in the slice exactly when the core's exact separating-axis test says
    the part collides there (points within 1e-9 of the boundary are left out)."""
    scene = SCENES[name]()
    rng = np.random.default_rng(7)
    box = cspace.view_box(scene)
    xy = np.column_stack([rng.uniform(box[0], box[2], 4000), rng.uniform(box[1], box[3], 4000)])
    thetas = [0.0, 0.7, 2.9, 5.5]
    for theta, region in zip(thetas, cspace.collision_regions(scene, thetas)):
        inside = shapely.contains_xy(region, xy[:, 0], xy[:, 1])
        far = shapely.distance(region.boundary, shapely.points(xy)) > 1e-9
        free = scene.collision_free(np.column_stack([xy, np.full(len(xy), theta)]))
        assert far.sum() > 3900
        assert np.array_equal(inside[far], ~free[far]), f"theta {theta}"
        assert 0 < inside.sum() < len(xy)


def test_encoded_slices_draw_the_region_with_its_holes():
    """What the page draws (quantised rings, holes clockwise) is the region up to the quantum: the
    ring scene's free pocket is a hole, and it stays one."""
    scene = scenes.load("ring")
    d = cspace.slices(scene, 12)
    q = d["quantum"]
    rng = np.random.default_rng(1)
    box = d["box"]
    xy = np.column_stack([rng.uniform(box[0], box[2], 3000), rng.uniform(box[1], box[3], 3000)])
    for theta, rings in zip(d["thetas"], d["rings"]):
        exact = cspace.collision_region(scene, theta)
        drawn = decode(rings, q)
        far = shapely.distance(exact.boundary, shapely.points(xy)) > 4 * q
        assert np.array_equal(shapely.contains_xy(drawn, xy[far, 0], xy[far, 1]),
                              shapely.contains_xy(exact, xy[far, 0], xy[far, 1]))
    assert any(len(r) > 1 for r in d["rings"])  # the pocket inside the frame: a hole


def test_run_data_matches_the_run(cup_result):
    res = cup_result
    d = run_data(res, slices=6)
    p = res.pairs
    fin = (p.persistence > 0) & ~p.complete
    g = d["diagram"]
    assert g["source"] == "pairs"
    assert sum(map(sum, g["counts"])) == fin.sum()
    assert sum(g["complete_counts"]) == p.complete.sum()
    # the numbered points are the reported pairs, one per cage, in rank order
    rp = res.reported_pairs
    assert len(rp) == len(res.cages)   # -1: a cage the slices found, not in this diagram
    assert [pt["rank"] for pt in g["points"]] == [k + 1 for k, i in enumerate(rp) if i >= 0]
    rp = rp[rp >= 0]
    for pt, i in zip(g["points"], rp):
        assert pt["death"] == pytest.approx(p.death[i], rel=1e-7)
        if not p.complete[i]:
            assert pt["birth"] == pytest.approx(p.birth[i], rel=1e-7)
    # the escape level segments lie on P = P(pose) + energy
    a, b = res.scene.gradient()
    for level, cage in zip(d["levels"], res.cages):
        lv = res.scene.potential_at(np.asarray(cage.pose)) + cage.energy
        for x, y in zip(level["x"], level["y"]):
            assert a * x + b * y == pytest.approx(lv, rel=1e-5)
    # cages: energies, normalised energy = energy / |grad P| (m g for gravity)
    c0 = d["cages"][0]
    assert c0["energy"] == pytest.approx(res.cages[0].energy, rel=1e-7)
    assert c0["normalized"] == pytest.approx(res.cages[0].energy / (res.scene.mass * 9.81), rel=1e-6)


def test_page_is_self_contained_and_small(cup_result, tmp_path):
    out = cup_result.report(tmp_path / "cup.html", slices=72)
    html = out.read_text()
    assert out.stat().st_size < 5_000_000
    # no external resource: no src/href to anything but in-page anchors
    assert not re.search(r'<(script|link|img|iframe)[^>]+(src|href)=', html)
    assert "Plotly" in html and html.count("<script") == 4
    d = page_data(html)
    assert d["kind"] == "run" and len(d["cspace"]["rings"]) == 72
    assert d["provenance"]["ebcage"] == __version__


def test_large_pages_carry_their_data_compressed(tmp_path):
    """Curved parts make large slices: the page then holds them gzipped, the same data, and stays
    far under 5 MB."""
    from ebcage.report import scene_report
    from ebcage.report.data import scene_only_data
    scene = compose_scene("star", "four-disc", "gravity")
    path = scene_report(scene, tmp_path / "star.html", slices=72)
    html = path.read_text()
    assert 'type="application/gzip+base64"' in html
    expect = json.loads(json.dumps(scene_only_data(scene, 72)))
    assert page_data(html)["cspace"] == expect["cspace"]
    assert len(json.dumps(expect["cspace"])) > 120_000 and path.stat().st_size < 4_900_000


def test_repr_html_and_short_repr(cup_result):
    r = repr(cup_result)
    assert len(r) < 160 and "cup" in r and "cage" in r
    h = cup_result._repr_html_()
    assert h.startswith("<iframe srcdoc=") and "&lt;!DOCTYPE html&gt;" in h
    s = scenes.load("ring")
    assert s._repr_html_().startswith("<iframe srcdoc=")
    assert len(repr(s)) < 160


def test_without_the_report_extra_notebooks_fall_back_to_text(cup_result, monkeypatch):
    import ebcage.report.html as html

    def missing():
        raise html.MissingExtra("the report needs plotly: install ebcage[report]")
    monkeypatch.setattr(html, "plotly_js", missing)
    assert cup_result._repr_html_() is None and scenes.load("cup")._repr_html_() is None
    with pytest.raises(ImportError, match=r"ebcage\[report\]"):
        cup_result.report("never.html")


def test_report_of_a_result_file_reruns_to_the_same_cages(cup_result, tmp_path):
    src = tmp_path / "cup.json"
    cup_result.to_json(src)
    out = report_file(src, tmp_path / "r.html", slices=8, command=["ebcage", "report"])
    d = page_data(out.read_text())
    assert d["problems"] == []
    assert d["diagram"]["source"] == "pairs"
    assert sum(map(sum, d["diagram"]["counts"])) == int(((cup_result.pairs.persistence > 0)
                                                         & ~cup_result.pairs.complete).sum())
    assert "same" in d["provenance"]["run"]["rerun"]
    assert d["provenance"]["inputs"]  # the result file's hash
    h = next(iter(d["provenance"]["inputs"].values()))
    import hashlib
    assert h == hashlib.sha256(src.read_bytes()).hexdigest()
    # without the rerun, the diagram holds the reported pairs only
    back = read_result(src, rerun=False)
    assert back.result.pairs is None
    d2 = run_data(back.result, doc=back.doc, slices=4)
    assert d2["diagram"]["source"] == "cages" and "counts" not in d2["diagram"]


def test_other_version_old_file_and_bad_files(cup_result, tmp_path):
    doc = cup_result.to_dict()
    other = dict(doc, ebcage="0.0.1")
    p = tmp_path / "other.json"
    p.write_text(json.dumps(other))
    d = page_data(report_file(p, tmp_path / "o.html", rerun=False, slices=4).read_text())
    assert any("0.0.1" in x for x in d["problems"])
    old = {k: v for k, v in doc.items() if k != "scene"}
    q = tmp_path / "old.json"
    q.write_text(json.dumps(old))
    with pytest.raises(SceneError, match="no 'scene'.*scene=SCENE"):
        report_file(q, tmp_path / "x.html", rerun=False)
    d = page_data(report_file(q, tmp_path / "x.html", scene="cup", rerun=False, slices=4).read_text())
    assert d["scene"]["name"] == "cup" and len(d["cages"]) == len(doc["cages"])
    # a scene that differs from the recorded one is drawn, and the difference is shown
    d = page_data(report_file(p, tmp_path / "y.html", scene="ring", rerun=False, slices=4).read_text())
    assert any("differs" in x for x in d["problems"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(dict(doc, cages=[{"pose": [0, "a", 0]}])))
    with pytest.raises(SceneError, match=r"cages\[0\]\.pose"):
        report_file(bad, tmp_path / "z.html", rerun=False)
    (tmp_path / "notres.json").write_text("[1, 2]")
    with pytest.raises(SceneError, match="not an ebcage result"):
        report_file(tmp_path / "notres.json", tmp_path / "z.html", rerun=False)
    assert not (tmp_path / "z.html").exists()


def test_a_rerun_that_disagrees_is_shown(cup_result, tmp_path):
    doc = cup_result.to_dict()
    doc["cages"][0]["energy"] = doc["cages"][0]["energy"] * 0.5
    p = tmp_path / "tampered.json"
    p.write_text(json.dumps(doc))
    d = page_data(report_file(p, tmp_path / "t.html", slices=4).read_text())
    assert any("differ" in x for x in d["problems"])


def test_command_errors_are_one_line_and_checked_first(cup_result, tmp_path, capsys, monkeypatch):
    from ebcage.cli import main
    src = tmp_path / "cup.json"
    cup_result.to_json(src)
    before = src.read_bytes()
    import ebcage.report.reading as reading

    def no_rerun(*a, **k):
        raise AssertionError("the output must be checked before any computation")
    monkeypatch.setattr(reading, "synthesize", no_rerun)
    for out, msg in [(src, "input"), (tmp_path / "r.txt", ".html"), (tmp_path, "directory"),
                     (src / "r.html", "not a directory")]:
        assert main(["report", str(src), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and msg in err, err
    assert src.read_bytes() == before
    assert main(["report", str(tmp_path / "missing.json"), "--out", str(tmp_path / "m.html")]) == 2
    assert "no result file" in capsys.readouterr().err
    monkeypatch.undo()
    assert main(["report", str(src), "--out", str(tmp_path / "ok.html"), "--slices", "6"]) == 0
    assert (tmp_path / "ok.html").stat().st_size > 4_000_000


def test_simulation_rows_and_escape_paths_are_shown(cup_result, tmp_path):
    rows = [{"mode": "perturb", "cage": 0, "ratio": r, "kinetic": r, "absolute": False, "trials": 10,
             "successes": s, "rate": s / 10, "ci_low": max(0, s / 10 - 0.2), "ci_high": min(1, s / 10 + 0.2)}
            for r, s in ((0.5, 10), (2.0, 4))]
    sim = tmp_path / "sim.json"
    sim.write_text(json.dumps({"rows": rows}))
    src = tmp_path / "cup.json"
    cup_result.to_json(src)
    d = page_data(report_file(src, tmp_path / "s.html", rerun=False, simulation=sim, escape_paths=1,
                              slices=4).read_text())
    assert [r["rate"] for r in d["simulation"]] == [1.0, 0.4]
    (esc,) = d["escape"]
    poses = np.asarray(esc["poses"])
    assert np.allclose(poses[0], cup_result.cages[0].pose, atol=1e-5)
    # the path's rise is an upper bound, so at least the certified lower bound
    assert esc["rise"] >= cup_result.cages[0].energy * (1 - 1e-6)
    assert d["cages"][0]["upper"] == pytest.approx(esc["upper"])
    assert esc["upper"] == pytest.approx(esc["rise"], rel=1e-5)
    (tmp_path / "nosim.json").write_text("{}")
    with pytest.raises(SceneError, match="simulate"):
        report_file(src, tmp_path / "s2.html", rerun=False, simulation=tmp_path / "nosim.json")


@pytest.mark.slow
def test_batch_report_with_failed_jobs(tmp_path):
    batch = pytest.importorskip("ebcage.batch")
    pytest.importorskip("pyarrow")
    from concurrent.futures import ThreadPoolExecutor

    from ebcage.report.batch import batch_report
    bad = tmp_path / "bad-part.json"
    bad.write_text('{"not json')
    spec = {"name": "t", "parts": ["tri1", "hex", str(bad)], "grippers": ["parallel-jaw", "zymark"],
            "potentials": ["gravity"], "grid": {"gripper.opening": [0.13, 0.16]}, "options": {"samples": 20000}}
    with ThreadPoolExecutor(1) as ex:
        batch.run(spec, ex, out=tmp_path / "results", threads=1)
    out = tmp_path / "rep" / "batch.html"
    written = batch_report(tmp_path / "results", out, job_reports=True)
    df = batch.load(tmp_path / "results")
    d = page_data(out.read_text())
    failed = int((df["status"] != "done").sum())
    assert failed == 4 and any(f"{failed} of {len(df)}" in p for p in d["problems"])
    assert [j["job_id"] for j in d["jobs"]] == list(df["job_id"])
    # heat map: the best energy per part and gripper, from the table itself
    done = df[df["status"] == "done"]
    for part, grip_row in zip(d["heatmap"]["parts"], d["heatmap"]["values"]):
        for grip, v in zip(d["heatmap"]["grippers"], grip_row):
            sel = done[(done["part_spec"].fillna(done["part"]) == part) & (done["gripper_spec"] == grip)]
            if len(sel) and np.isinf(float(sel["best_energy"].max())):
                assert v == "complete"   # e.g. the hex in the zymark box, certified complete by the slices
            elif len(sel):
                assert v == pytest.approx(float(sel["best_energy"].max()))
            else:
                assert v is None
    cells = [v for row in d["heatmap"]["values"] for v in row]
    assert "complete" in cells and any(isinstance(v, float) for v in cells)  # both kinds of cell were checked
    # one report per finished job, linked from its row
    assert len(written) == 1 + len(done)
    for j in d["jobs"]:
        if j["status"] == "done":
            target = out.parent / j["_report"]
            assert target.exists() and page_data(target.read_text())["kind"] == "run"
            assert (out.parent / j["_result"]).exists()
        else:
            assert "_report" not in j and j["error"]
    assert {t["value"] for t in d["trends"] if t["parameter"] == "gripper.opening"} == {0.13, 0.16}
    from ebcage.report.batch import BatchReport
    assert BatchReport(tmp_path / "results")._repr_html_().startswith("<iframe srcdoc=")
    assert math.isfinite(d["trends"][0]["median_energy"])


def test_batch_folder_errors(tmp_path):
    pytest.importorskip("ebcage.batch")
    from ebcage.errors import ParameterError
    from ebcage.report.batch import batch_report
    with pytest.raises(ParameterError, match="not a batch results folder"):
        batch_report(tmp_path, tmp_path / "x.html")
    assert not Path(tmp_path / "x.html").exists()


@pytest.mark.slow
def test_push_sweep_report_shows_every_direction(tmp_path):
    from ebcage.pushing import push_sweep
    from ebcage.report.html import read_data
    res = push_sweep(scenes.load("v-push"), directions=3, angle_limit=0.5, samples=15_000)
    d = read_data(res.report(tmp_path / "push.html", slices=6).read_text())
    v = np.asarray(scenes.load("v-push").potential.direction)
    turned = [(np.cos(a) * v[0] - np.sin(a) * v[1], np.sin(a) * v[0] + np.cos(a) * v[1]) for a, _ in res.sweep]
    expect = sorted((round(float(x), 6), round(float(y), 6)) for x, y in turned)
    assert len(expect) == 3
    assert sorted((round(x, 6), round(y, 6)) for x, y in d["push_directions"]) == expect
    assert all("direction" in c and "reachable" in c for c in d["cages"])
    # read back from its file, the sweep is not rerun, and the page says the diagram is partial
    res.to_json(tmp_path / "push.json")
    d = read_data(report_file(tmp_path / "push.json", tmp_path / "p2.html", slices=6).read_text())
    assert d["diagram"]["source"] == "cages" and d["diagram"]["note"]


@pytest.mark.slow
def test_bound_vs_samples_data_history_note_and_convergence_reruns(cup_result, tmp_path, capsys):
    """Issue 16: the figure's rows are the run's history; a single-pass run's page carries the one-line
    note instead; --convergence K reruns it at K halved sample counts, each point equal to a direct
    run at that count, with one progress line per rerun on stderr."""
    from ebcage.cli import main
    from ebcage.report.data import NO_HISTORY
    refined = synthesize(scenes.load("cup"), samples=16_000, seed=3, refine=1)
    conv = run_data(refined, slices=4)["convergence"]
    assert [r["samples"] for r in conv["rows"]] == [h["samples"] for h in refined.history] == [9_600, 16_000]
    assert conv["rows"][-1]["lower"] == pytest.approx(refined.best.energy, rel=1e-7)
    assert conv["source"] == "refinement rounds"
    single = run_data(cup_result, slices=4)["convergence"]
    assert single["rows"] == [] and single["note"] == NO_HISTORY and "--convergence K" in NO_HISTORY

    src = tmp_path / "cup.json"
    cup_result.to_json(src)
    assert main(["report", str(src), "--out", str(tmp_path / "c.html"), "--slices", "4", "--no-rerun",
                 "--convergence", "2"]) == 0
    err = capsys.readouterr().err
    assert "convergence 1/2: 7500 samples" in err and "convergence 2/2: 15000 samples" in err
    rows = page_data((tmp_path / "c.html").read_text())["convergence"]["rows"]
    assert [r["samples"] for r in rows] == [7_500, 15_000, 30_000]
    for r in rows[:-1]:  # each rerun is the run of the same seed and options at that count
        direct = synthesize(scenes.load("cup"), samples=r["samples"], seed=3)
        assert r["lower"] == pytest.approx(direct.best.energy, rel=1e-7)
    assert rows[-1]["lower"] == pytest.approx(cup_result.best.energy, rel=1e-7)
    # a result with a history is drawn from it: no reruns
    refined.to_json(tmp_path / "refined.json")
    assert main(["report", str(tmp_path / "refined.json"), "--out", str(tmp_path / "r.html"), "--slices", "4",
                 "--no-rerun", "--convergence", "2"]) == 0
    assert "convergence 1/2" not in capsys.readouterr().err
    # the rerun for the diagram redoes the first pass and the round: the file's cages again
    back = read_result(tmp_path / "refined.json")
    assert back.problems == [] and back.rerun.endswith(f"the same {len(refined.cages)} cage(s)")
    assert [r["samples"] for r in page_data((tmp_path / "r.html").read_text())["convergence"]["rows"]] == \
        [9_600, 16_000]
