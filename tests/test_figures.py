"""Figures fit for a paper (issue 11): units on the axes, titles that say what is shown, cages
numbered as in the summary, the force drawn, formats by extension, size and resolution."""

import matplotlib

matplotlib.use("Agg")  # the tests draw off-screen; library code never forces a backend

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import ebcage  # noqa: E402
from ebcage.library import scenes  # noqa: E402
from ebcage.plotting import plot_result, pyplot  # noqa: E402
from ebcage.pushing import push_sweep  # noqa: E402
from ebcage.results import Result  # noqa: E402


@pytest.fixture(scope="module")
def cup_result():
    return ebcage.synthesize(scenes.load("cup"), samples=20_000, seed=0)


def test_result_figure_labels_units_titles_and_numbers(cup_result):
    fig = plot_result(cup_result)
    cages, diagram = fig.axes[0], fig.axes[1]
    assert cages.get_xlabel() == "x (m)" and cages.get_ylabel() == "y (m)"
    assert "(J)" in diagram.get_xlabel() and "(J)" in diagram.get_ylabel()
    n = len(cup_result.cages)
    assert cages.get_title().startswith(f"cup: {n} cage")
    assert "shown" not in cages.get_title() or n > 6
    texts = [t.get_text() for t in cages.texts]
    assert [str(i + 1) for i in range(min(n, 6))] == [t for t in texts if t.isdigit()]
    assert "gravity" in texts
    # the legend sits outside the axes, right of them, so it never covers the gripper
    legend = cages.get_legend()
    fig.canvas.draw()
    assert legend.get_window_extent().x0 >= cages.get_window_extent().x1 - 1
    # the diagram numbers the cages found by the complex with their rank
    first = 1 + next(k for k, c in enumerate(cup_result.cages) if c.found_by == "complex")
    assert any(t.get_text() == f"#{first}" for t in diagram.texts)
    pyplot().close(fig)


def test_many_voids_are_drawn_as_a_density(cup_result):
    fig = plot_result(cup_result, panels=("diagram",))
    from matplotlib.collections import PolyCollection
    assert any(isinstance(c, PolyCollection) for c in fig.axes[0].collections)  # hexbin
    pyplot().close(fig)


def test_push_figure_names_the_directions():
    res = push_sweep(scenes.load("v-push"), 3, samples=20_000, seed=0)
    fig = plot_result(res)
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert any(t.startswith("push force") for t in texts)
    assert "push direction" in fig.axes[1].get_title()
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert all("push" in label and "deg" in label for label in labels)
    pyplot().close(fig)


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".pdf", b"%PDF"), (".svg", b"<?xml")])
def test_formats_by_extension_size_and_dpi(tmp_path, cup_result, suffix, magic):
    f = tmp_path / f"fig{suffix}"
    cup_result.plot(f, size=(5, 3), dpi=80, panels=("cages",))
    assert f.read_bytes()[:len(magic)] == magic


def test_a_result_read_from_a_file_draws_its_cages(tmp_path, cup_result):
    cup_result.to_json(tmp_path / "r.json")
    fig = Result.from_json(tmp_path / "r.json").plot()
    assert len([a for a in fig.axes if a.get_xlabel() == "x (m)"]) == 1
    pyplot().close(fig)


def test_escape_path_figure_has_energy_on_an_energy_axis():
    a = ebcage.analyze(scenes.load("cup"), (0.0, 0.04976, 0.0), samples=20_000)
    fig = a.plot()
    scene_ax, slice_ax, energy_ax = fig.axes[:3]
    assert scene_ax.get_xlabel() == "x (m)" and slice_ax.get_ylabel() == "y (m)"
    assert energy_ax.get_ylabel() == "energy above the pose (J)"
    # no level lines in the metre axes: the bounds are horizontal lines on the energy axis
    assert not slice_ax.texts
    ys = [line.get_ydata()[0] for line in energy_ax.lines[1:]]
    assert np.allclose(sorted(ys), sorted([a.lower, a.upper]))
    pyplot().close(fig)
