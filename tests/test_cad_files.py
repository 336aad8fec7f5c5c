"""CAD drawings as users export them: LINE/ARC chains joined into outlines (with holes), blocks,
malformed headers and entities, and flattening budgets checked before any work.

The drawings are written here with ezdxf (no public DXF ships in a PyPI package we may use).
"""

import math

import numpy as np
import pytest
import shapely

from _cli import call, run
from ebcage.errors import GeometryError, ParameterError
from ebcage.importing import compose_scene

ezdxf = pytest.importorskip("ezdxf")
pytest.importorskip("ezdxf.edgeminer")
pytest.importorskip("svgelements")


def run_cli(*args, cwd=None):
    """The command in this process (``ebcage.cli.main``: the same status and stderr); the open-chain
    refusal runs the real process."""
    return call(*args, cwd=cwd)


def one_line_error(proc, *words):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ebcage: error:"), proc.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert "Traceback" not in proc.stderr


def slot_with_hole(msp, rng, gap=0.0):
    """A slot (two lines and two half-circle arcs, 60 x 20 mm) with a round hole drawn as two
    arcs, every edge in a random direction and order; returns the exact shapely region in mm.
    """
    edges = [("line", (0, 0), (40, 0)), ("arc", (40, 10), 10, -90, 90), ("line", (40, 20), (0, 20)),
             ("arc", (0, 10), 10, 90, 270), ("arc", (20, 10), 4, 0, 180), ("arc", (20, 10), 4, 180, 360)]
    for k in rng.permutation(len(edges)):
        kind, *a = edges[k]
        if kind == "line":
            p, q = (a[0], a[1]) if rng.random() < 0.5 else (a[1], a[0])
            msp.add_line((p[0] + gap * rng.random(), p[1]), q)
        else:
            msp.add_arc(a[0], a[1], a[2], a[3])
    outer = shapely.Point(0, 10).buffer(10, quad_segs=4096).union(shapely.Point(40, 10).buffer(10, quad_segs=4096)) \
        .union(shapely.box(0, 0, 40, 20))
    return outer.difference(shapely.Point(20, 10).buffer(4, quad_segs=4096))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_line_arc_chains_make_an_outline_with_a_hole(tmp_path, seed):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4  # mm
    exact = slot_with_hole(doc.modelspace(), np.random.default_rng(seed))
    doc.saveas(tmp_path / "slot.dxf")
    scene = compose_scene(f"{tmp_path}/slot.dxf:tolerance=0.00005,max_vertices=0", "parallel-jaw")
    assert len(scene.holes) == 1
    region = shapely.Polygon(scene.polygon, scene.holes)
    truth = shapely.affinity.scale(exact, 1e-3, 1e-3, origin=(0, 0))
    truth = shapely.affinity.translate(truth, *(-np.array(truth.centroid.coords[0])))
    # inner approximation within the tolerance: inside the drawn part, and close to it
    assert truth.buffer(1e-9).covers(region)
    assert shapely.hausdorff_distance(region.boundary, truth.boundary, densify=0.01) <= 2 * 5e-5 + 1e-7
    assert 0 < truth.area - region.area <= 2 * 5e-5 * truth.length
    assert scene.source["object"]["units"] == "mm" and scene.source["object"]["gap"] == 1e-6


def test_gap_option_joins_ends_that_do_not_quite_meet(tmp_path):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    slot_with_hole(doc.modelspace(), np.random.default_rng(5), gap=0.02)  # line ends up to 0.02 mm apart
    doc.saveas(tmp_path / "gappy.dxf")
    with pytest.raises(GeometryError, match=r"open chain"):
        compose_scene(f"{tmp_path}/gappy.dxf", "parallel-jaw")
    scene = compose_scene(f"{tmp_path}/gappy.dxf:gap=0.00005", "parallel-jaw")
    assert len(scene.holes) == 1


def test_no_closed_loop_says_how_many_open_chains(tmp_path):
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_line((0, 0), (1, 0))
    msp.add_line((1, 0), (1, 1))           # one chain of two lines
    msp.add_arc((5, 5), 1, 0, 90)          # a second chain
    doc.saveas(tmp_path / "open.dxf")
    proc = run("import", "--object", str(tmp_path / "open.dxf"), "--gripper", "parallel-jaw",
               "--out", str(tmp_path / "s.json"))
    one_line_error(proc, "no closed outline", "2 open chain(s)", "gap=")
    assert not (tmp_path / "s.json").exists()


def test_open_chain_beside_a_closed_outline_is_refused_not_dropped(tmp_path):
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_circle((0, 0), 0.05)
    msp.add_line((0.1, 0), (0.2, 0))
    doc.saveas(tmp_path / "stray.dxf")
    with pytest.raises(GeometryError, match=r"1 open chain\(s\).*layer=NAME"):
        compose_scene(f"{tmp_path}/stray.dxf", "parallel-jaw")


def test_fingers_inside_insert_blocks_are_expanded(tmp_path):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    finger = doc.blocks.new("FINGER")
    for a, b in [((0, 0), (10, 0)), ((10, 0), (10, 40)), ((10, 40), (0, 40)), ((0, 40), (0, 0))]:
        finger.add_line(a, b)
    msp = doc.modelspace()
    msp.add_blockref("FINGER", (-40, 0))
    msp.add_blockref("FINGER", (30, 0), dxfattribs={"rotation": 90})  # a rotated copy too
    doc.saveas(tmp_path / "fingers.dxf")
    scene = compose_scene("hex", f"{tmp_path}/fingers.dxf")
    assert len(scene.gripper) == 2
    boxes = sorted(shapely.Polygon(g).bounds for g in scene.gripper)
    np.testing.assert_allclose(boxes[0], (-0.04, 0, -0.03, 0.04), atol=1e-9)
    np.testing.assert_allclose(boxes[1], (-0.01, 0, 0.03, 0.01), atol=1e-9)


def test_closed_polylines_with_bulges_and_ellipses(tmp_path):
    doc = ezdxf.new()
    msp = doc.modelspace()
    # a stadium as one closed LWPOLYLINE with two half-circle bulges, and an ellipse hole
    msp.add_lwpolyline([(0, 0, 0, 0, 0), (0.04, 0, 0, 0, 1), (0.04, 0.02, 0, 0, 0), (0, 0.02, 0, 0, 1)],
                       format="xyseb", close=True)
    msp.add_ellipse((0.02, 0.01), major_axis=(0.006, 0), ratio=0.5)
    doc.saveas(tmp_path / "stadium.dxf")
    scene = compose_scene(f"{tmp_path}/stadium.dxf:max_vertices=0", "parallel-jaw")
    area = 0.04 * 0.02 + math.pi * 0.01 ** 2 - math.pi * 0.006 * 0.003
    got = shapely.Polygon(scene.polygon, scene.holes).area
    assert got < area and got == pytest.approx(area, rel=2e-2)


def test_text_insunits_and_a_missing_subclass_marker_are_named(tmp_path):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_lwpolyline([(0, 0), (40, 0), (40, 20), (0, 20)], close=True)
    doc.saveas(tmp_path / "good.dxf")
    text = (tmp_path / "good.dxf").read_text()
    i = text.index("$INSUNITS")
    j = text.index("\n 70\n", i) + 5
    k = text.index("\n", j)
    (tmp_path / "units.dxf").write_text(text[:j] + "mm" + text[k:])
    (tmp_path / "marker.dxf").write_text(text.replace("100\nAcDbPolyline\n", ""))
    out = ("--out", str(tmp_path / "s.json"))
    one_line_error(run_cli("import", "--object", str(tmp_path / "units.dxf"), "--gripper", "parallel-jaw", *out),
                   "$INSUNITS is 'mm', not a unit code")
    proc = run_cli("import", "--object", str(tmp_path / "marker.dxf"), "--gripper", "parallel-jaw", *out)
    one_line_error(proc, "lacks the AcDbPolyline subclass marker")
    assert "missing 'AcDbPolyline'" not in proc.stderr  # not ezdxf's internal wording


def test_flattening_budgets_are_checked_before_any_curve_is_drawn(tmp_path):
    doc = ezdxf.new()
    doc.modelspace().add_circle((0, 0), 0.05)
    doc.saveas(tmp_path / "circle.dxf")
    with pytest.raises(GeometryError, match=r"segments, over the limit .* larger tolerance="):
        compose_scene(f"{tmp_path}/circle.dxf:tolerance=1e-12", "parallel-jaw")
    arcs = " ".join(f"A 1 1 0 0 1 {i + 1} 0" for i in range(2000))
    (tmp_path / "arcs.svg").write_text(f'<svg xmlns="http://www.w3.org/2000/svg"><path d="M0,0 {arcs} '
                                       'L 2000,-50 L 0,-50 Z"/></svg>')
    one_line_error(run_cli("import", "--object", f"{tmp_path}/arcs.svg:tolerance=1e-12", "--gripper", "parallel-jaw",
                           "--out", str(tmp_path / "s.json")), "segments, over the limit")


def test_segment_counts_match_the_bounds():
    from ebcage.importing.dxf import arc_steps, wang_steps
    # a circle of radius 1 at tolerance t: chords of sagitta <= t
    n = arc_steps(1.0, 2 * math.pi, 1e-4)
    assert 1 - math.cos(math.pi / n) <= 1e-4 < 1 - math.cos(math.pi / (n - 1))
    # Wang's bound on a cubic: the uniform chords stay within the tolerance of the curve
    ctrl = np.array([[0, 0], [1, 3], [3, -2], [4, 1]], float)

    def bezier(t):
        t = np.asarray(t, float)[:, None]
        return ((1 - t) ** 3 * ctrl[0] + 3 * (1 - t) ** 2 * t * ctrl[1] + 3 * (1 - t) * t ** 2 * ctrl[2]
                + t ** 3 * ctrl[3])
    k = wang_steps(ctrl, 1e-3)
    chords = shapely.LineString(bezier(np.linspace(0, 1, k + 1)))
    dense = shapely.points(bezier(np.linspace(0, 1, 20001)))
    assert shapely.distance(chords, dense).max() <= 1e-3
    coarse = shapely.LineString(bezier(np.linspace(0, 1, k // 2 + 1)))
    assert shapely.distance(coarse, dense).max() > 1e-3  # the bound is not wildly loose


def test_a_large_polyline_is_simplified_without_quadratic_work(tmp_path):
    """100,000 vertices in one LWPOLYLINE: reduced first by an eroded copy, then simplified
    inside the original; the result lies inside the drawn outline.
    """
    t = np.linspace(0, 2 * np.pi, 100_000, endpoint=False)
    r = 0.05 * (1 + 0.1 * np.cos(7 * t))
    pts = np.column_stack([r * np.cos(t), r * np.sin(t)])
    doc = ezdxf.new()
    polyline = doc.modelspace().add_lwpolyline([], close=True)
    # the vertices (x, y, start width, end width, bulge) in one array: the same file as
    # add_lwpolyline(points) writes, without ezdxf's point-by-point append (quadratic in numpy copies)
    polyline.lwpoints.extend(np.column_stack([pts, np.zeros((len(pts), 3))]))
    doc.saveas(tmp_path / "big.dxf")
    scene = compose_scene(f"{tmp_path}/big.dxf", "parallel-jaw")
    assert len(scene.polygon) <= 120
    drawn = shapely.Polygon(pts - shapely.Polygon(pts).centroid.coords[0])
    assert drawn.buffer(1e-12).covers(shapely.Polygon(scene.polygon))
    assert shapely.Polygon(scene.polygon).area > 0.97 * drawn.area


def test_bad_gap_and_svg_units(tmp_path):
    (tmp_path / "sq.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg"><rect x="0" y="0" width="40" '
                                     'height="20"/></svg>')
    px = compose_scene(f"{tmp_path}/sq.svg", "parallel-jaw")
    mm = compose_scene(f"{tmp_path}/sq.svg:units=mm", "parallel-jaw")
    assert shapely.Polygon(mm.polygon).area == pytest.approx(0.04 * 0.02)
    assert shapely.Polygon(px.polygon).area == pytest.approx((40 * 0.0254 / 96) * (20 * 0.0254 / 96))
    with pytest.raises(ParameterError, match="units must be one of px, m, mm"):
        compose_scene(f"{tmp_path}/sq.svg:units=furlong", "parallel-jaw")
