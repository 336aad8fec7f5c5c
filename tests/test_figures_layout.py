"""Figures that go into a paper as they are (issue 27): on scenes that crowd them (a long file
name, nine cages in a row of pockets, a URDF hand, batches with and without a grid, an
optimisation study), no two texts overlap and every text lies inside the figure, measured with
matplotlib's renderer after a draw; the +inf row holds the complete cages; the paper style gives
column widths, embedded TrueType fonts and the colour-blind-safe palette; titles that had to be
shortened keep their full text in the file's metadata; batch labels are file stems."""

import dataclasses
import json
from concurrent.futures import ThreadPoolExecutor

import matplotlib

matplotlib.use("Agg")  # the tests draw off-screen; library code never forces a backend

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import shapely  # noqa: E402

import ebcage  # noqa: E402
from _text_layout import drawn_texts, overlaps  # noqa: E402
from ebcage.importing import compose_scene  # noqa: E402
from ebcage.library import scenes  # noqa: E402
from ebcage.plotting import plot_result, pyplot  # noqa: E402
from ebcage.plotting._common import COLUMN_WIDTHS, PAPER_COLORS  # noqa: E402
from ebcage.plotting.scene import plot_scene_preview  # noqa: E402

LONG = "bracket_assembly_left_hand_revision_17_exported_from_the_cad_system_final_v2"
STYLES = (None, "paper")


def comb_scene():
    """Nine pockets side by side: nine cages of equal energy, close together."""
    teeth = [shapely.box(-0.09 + 0.02 * k, 0.0, -0.085 + 0.02 * k, 0.03) for k in range(10)]
    comb = shapely.union_all([shapely.box(-0.09, -0.01, 0.095, 0.0)] + teeth)
    return compose_scene(shapely.Point(0, 0).buffer(0.006, 8), comb, "gravity")


@pytest.fixture(scope="module")
def crowded():
    """The comb's cages under a long file name (the name a part exported from CAD gets)."""
    scene = dataclasses.replace(comb_scene(), name=f"{LONG}.stl in comb_gripper_{LONG}.dxf")
    return ebcage.synthesize(scene, samples=30_000, seed=1)


@pytest.fixture(scope="module")
def urdf_hand(tmp_path_factory):
    pytest.importorskip("yourdfpy")
    d = tmp_path_factory.mktemp("hand")
    (d / "three_finger_hand.urdf").write_text("""<?xml version="1.0"?>
<robot name="three-finger">
  <link name="palm"><collision><origin xyz="0 -0.08 0"/><geometry><box size="0.22 0.02 0.02"/></geometry>
  </collision></link>
  <link name="left"><collision><geometry><box size="0.015 0.13 0.02"/></geometry></collision></link>
  <link name="right"><collision><geometry><box size="0.015 0.13 0.02"/></geometry></collision></link>
  <link name="lip"><collision><geometry><box size="0.02 0.01 0.02"/></geometry></collision></link>
  <joint name="left_slide" type="prismatic"><parent link="palm"/><child link="left"/><origin xyz="-0.085 -0.025 0"/>
    <axis xyz="1 0 0"/><limit lower="-0.02" upper="0.02" effort="1" velocity="1"/></joint>
  <joint name="right_fixed" type="fixed"><parent link="palm"/><child link="right"/><origin xyz="0.085 -0.025 0"/>
  </joint>
  <joint name="lip_fixed" type="fixed"><parent link="palm"/><child link="lip"/><origin xyz="0.07 0.035 0"/>
  </joint>
</robot>
""")
    scene = compose_scene("hex", f"{d}/three_finger_hand.urdf:left_slide=0.0", "gravity")
    return ebcage.synthesize(scene, samples=20_000, seed=0)


def assert_clean(fig, what):
    problems = overlaps(fig)
    assert not problems, f"{what}: " + "; ".join(problems[:6])


@pytest.mark.parametrize("style", STYLES)
def test_crowded_result_figure_has_no_overlapping_text(crowded, style):
    assert len(crowded.cages) >= 8
    fig = plot_result(crowded, top=9, style=style)
    assert_clean(fig, "nine cages under a long name")
    title = fig.axes[0].get_title()
    assert "\n" in title or title.endswith("…")   # wrapped to the panel, not run into the diagram
    shown = [t for t in fig.axes[0].texts if t.get_text().isdigit()]
    assert len(shown) == 9 and sum(t.get_visible() for t in shown) >= 5   # the numbers found room
    pyplot().close(fig)


@pytest.fixture(scope="module")
def library_result():
    """The run of a library scene (20,000 samples, seed 1), made once per module for the tests
    (and styles) that draw it."""
    done = {}

    def result(name):
        if name not in done:
            done[name] = ebcage.synthesize(scenes.load(name), samples=20_000, seed=1)
        return done[name]
    return result


@pytest.mark.parametrize("name", ["cup", "ring", "v-push", "v-gravity"])
@pytest.mark.parametrize("style", STYLES)
def test_library_scenes_figures_have_no_overlapping_text(library_result, name, style):
    res = library_result(name)
    fig = plot_result(res, style=style)
    assert_clean(fig, name)
    pyplot().close(fig)


def test_complete_cages_sit_on_the_labelled_infinity_row(library_result):
    res = library_result("ring")
    assert res.cages[0].complete
    fig = plot_result(res, panels=("diagram",))
    ax = fig.axes[0]
    fig.canvas.draw()
    labels = {t.get_text(): loc for t, loc in zip(ax.get_yticklabels(), ax.get_yticks())}
    assert "+inf" in labels
    inf_row = labels["+inf"]
    assert all(v < inf_row for v in ax.get_yticks() if v != inf_row)   # no finite tick on or above it
    # the reported complete cage is drawn on that row, and the legend says where
    tri = [c for c in ax.collections if c.get_label() == "reported complete cages"]
    assert tri and np.allclose(tri[0].get_offsets()[:, 1], inf_row)
    assert any("+inf" in t.get_text() for t in ax.get_legend().get_texts())
    pyplot().close(fig)


@pytest.mark.parametrize("style", STYLES)
def test_urdf_hand_figures(urdf_hand, style, tmp_path):
    assert urdf_hand.cages
    fig = plot_result(urdf_hand, style=style)
    assert_clean(fig, "URDF hand result")
    pyplot().close(fig)
    preview = plot_scene_preview(urdf_hand.scene, tmp_path / "preview.png")
    assert_clean(preview, "URDF hand preview")


def test_escape_path_figure_has_no_overlapping_text():
    res = ebcage.synthesize(scenes.load("cup"), samples=20_000, seed=0)
    a = ebcage.analyze(res.scene, res.cages[0].pose, samples=20_000, seed=0, time_limit=5)
    fig = a.plot()
    assert_clean(fig, "escape path")
    pyplot().close(fig)


def test_paper_style_pdf_embeds_truetype_fonts_and_keeps_the_full_title(crowded, tmp_path):
    pdf, png, svg = tmp_path / "f.pdf", tmp_path / "f.png", tmp_path / "f.svg"
    fig = plot_result(crowded, pdf, style="paper")
    assert fig.get_figwidth() == pytest.approx(COLUMN_WIDTHS["double"])
    data = pdf.read_bytes()
    assert b"/FontFile2" in data and b"/Subtype /Type3" not in data   # TrueType (Type 42), embedded
    assert LONG.encode() in data   # the full title, in the PDF's Info /Title
    # the cages take the Okabe-Ito colours
    first = [p for p in fig.axes[0].patches if p.get_label().startswith("#1")][0]
    assert matplotlib.colors.to_hex(first.get_edgecolor()) == PAPER_COLORS[0].lower()
    plot_result(crowded, png, size="single", style="paper")
    from PIL import Image
    with Image.open(png) as im:
        assert LONG in im.info["Title"]
    plot_result(crowded, svg, style="paper")
    text = svg.read_text()
    assert "<dc:title>" in text and LONG in text and "<text" in text   # text kept as text (svg.fonttype none)


def test_cli_style_paper_and_column_size(tmp_path, capsys):
    from ebcage.cli import main
    out = tmp_path / "ring.pdf"
    assert main(["synth", "ring", "--samples", "5000", "--quiet", "--plot", str(out), "--style", "paper",
                 "--size", "single"]) == 0
    assert b"/FontFile2" in out.read_bytes()
    with pytest.raises(SystemExit) as bad:
        main(["synth", "ring", "--samples", "5000", "--quiet", "--plot", str(tmp_path / "x.png"), "--style", "poster"])
    assert bad.value.code == 2 and not (tmp_path / "x.png").exists()
    assert "invalid choice: 'poster'" in capsys.readouterr().err


# --------------------------------------------------------------------- batches
@pytest.fixture(scope="module")
def batch_folder(tmp_path_factory):
    """The results folder of ``_batch`` for a grid, run once per module for the tests (and styles)
    that read it."""
    done = {}

    def folder(grid):
        key = json.dumps(grid, sort_keys=True)
        if key not in done:
            done[key] = _batch(tmp_path_factory.mktemp("batch"), grid)
        return done[key]
    return folder


def _batch(tmp_path, grid):
    pytest.importorskip("pyarrow")
    from ebcage.batch.run import run
    parts = tmp_path / "parts" / "deeply" / "nested"
    parts.mkdir(parents=True)
    part = parts / f"{LONG}.wkt"
    part.write_text(shapely.Point(0, 0).buffer(0.02, 4).wkt)
    spec = {"name": "layout", "seed": 3, "parts": [str(part), "hex"], "grippers": ["parallel-jaw"],
            "potentials": ["gravity"], "grid": grid, "options": {"samples": 6000, "filtration": "sharp"}}
    out = tmp_path / "results"
    with ThreadPoolExecutor(1) as ex:
        res = run(spec, ex, out=out, isolate=False)
    assert res.failed == 0
    return out


@pytest.mark.parametrize("grid", [{}, {"gripper.opening": [0.12, 0.13, 0.14]}])
@pytest.mark.parametrize("style", STYLES)
def test_batch_summary_figure(batch_folder, grid, style):
    from ebcage.plotting.batch import plot_batch_summary
    out = batch_folder(grid)
    fig = plot_batch_summary(out, style=style)
    assert_clean(fig, f"batch summary, grid {grid}")
    rows = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert any(r.startswith(LONG[:20]) or r.startswith("bracket") for r in rows)
    assert not any("/" in r for r in rows)   # file stems, not paths
    assert len(fig.axes) == (3 if not grid else 4)   # heat map (+ its colour bar), trends per grid key, failures
    for ax in fig.axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert not label or "(J)" in label or label in ("part", "gripper", "failed jobs") or \
                label.startswith("gripper.opening"), label
    pyplot().close(fig)


def test_batch_report_lists_only_grid_parameters(batch_folder):
    pytest.importorskip("plotly")
    from ebcage.report.batch import batch_data
    plain = batch_data(batch_folder({}))
    assert plain["grid"] == [] and plain["trends"] == []
    assert "cpu_job" not in plain["columns"][:8]
    assert {j["part"] for j in plain["jobs"]} == {LONG, "hex"}   # stems; the spec is the cell's tooltip
    assert all("/" in j["_part_spec"] for j in plain["jobs"] if j["part"] == LONG)
    gridded = batch_data(batch_folder({"gripper.opening": [0.12, 0.13, 0.14]}))  # the summary's grid
    assert gridded["grid"] == ["gripper.opening"]
    assert {t["parameter"] for t in gridded["trends"]} == {"gripper.opening"}


# --------------------------------------------------------------------- a design study
@pytest.mark.slow
def test_optimize_study_figures(tmp_path):
    pytest.importorskip("optuna")
    from ebcage.optimize.study import Problem, run_study
    from ebcage.optimize.winner import bracket
    from ebcage.plotting.optimize import plot_design, plot_history, plot_importance
    problem = Problem("parallel-jaw", None, parts=["hex", "L"], potential="gravity", samples=8000, seed=0)
    result = run_study(problem, 4, seed=0, threads=1)
    brackets = bracket(problem, result.best_params, time_limit=2, seed=0, simulate=False)
    for style in STYLES:
        fig = plot_design(brackets, title=result.best_spec, style=style)
        assert_clean(fig, "best design")
        # no empty band: the texts and panels fill the height
        boxes = [b for _, b in drawn_texts(fig)] + [ax.get_window_extent() for ax in fig.axes]
        used = max(b.y1 for b in boxes) - min(b.y0 for b in boxes)
        assert used > 0.85 * fig.bbox.height
        pyplot().close(fig)
        fig = plot_history(result, style=style)
        assert_clean(fig, "history")
        assert "(J)" in fig.axes[0].get_ylabel()
        pyplot().close(fig)
        imp = result.importances()
        if imp:
            fig = plot_importance(imp, style=style)
            assert_clean(fig, "importance")
            pyplot().close(fig)


def test_log_lines_print_numbers_as_numbers(tmp_path, capsys):
    from ebcage.cli import main
    res = tmp_path / "ring.json"
    assert main(["synth", "ring", "--samples", "5000", "--quiet", "--out", str(res)]) == 0
    assert main(["analyze", str(res), "--cage", "1", "--samples", "5000", "--no-upper"]) == 0
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if "analysing pose" in x)
    assert "np." not in line and "float64" not in line
    pose = json.loads(line.split("analysing pose ")[1].split(" with")[0])
    assert len(pose) == 3 and all(isinstance(v, float) for v in pose)
