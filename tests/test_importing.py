"""Parts and grippers from files (meshes, DXF, SVG, WKT, GeoJSON, URDF) against the geometry the
tests wrote into them; compose_scene and scene files with references; the import/show commands
and their one-line errors."""

import json
import warnings

import numpy as np
import pytest
import shapely

import ebcage
from _cli import call, run
from _urdf import mesh, two_finger
from ebcage import library
from ebcage.errors import EbcageError, GeometryError, ParameterError, SceneError
from ebcage.importing import compose_scene, load_scene

trimesh = pytest.importorskip("trimesh")
ezdxf = pytest.importorskip("ezdxf")
pytest.importorskip("ezdxf.path")
pytest.importorskip("svgelements")
pytest.importorskip("yourdfpy")

L_MM = shapely.Polygon([(0, 0), (80, 0), (80, 30), (30, 30), (30, 80), (0, 80)])
WASHER_MM = shapely.Point(0, 0).buffer(30, 16).difference(shapely.Point(0, 0).buffer(12, 16))


def _same(poly_a, poly_b, tol):
    """Two shapely polygons agree within ``tol`` (Hausdorff distance of their boundaries)."""
    return shapely.hausdorff_distance(poly_a.boundary, poly_b.boundary) <= tol


def _region(scene):
    return shapely.Polygon(scene.polygon, scene.holes)


def _centred_m(poly_mm):
    p = shapely.affinity.scale(poly_mm, 1e-3, 1e-3, origin=(0, 0))
    c = p.centroid
    return shapely.affinity.translate(p, -c.x, -c.y)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("parts")
    trimesh.creation.extrude_polygon(L_MM, 20).export(d / "L.stl")
    trimesh.creation.extrude_polygon(WASHER_MM, 5).export(d / "washer.stl")
    open_box = trimesh.creation.box([10, 10, 10])
    open_box.update_faces(np.arange(len(open_box.faces)) > 1)  # one face gone: not closed
    open_box.export(d / "open.stl")
    (d / "corrupt.stl").write_bytes(b"solid x\nfacet normal nonsense\n")
    # DXF in mm: the L with a round hole, and a closed spline part on another layer
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_lwpolyline(list(L_MM.exterior.coords)[:-1], close=True, dxfattribs={"layer": "L"})
    msp.add_circle((15, 15), 5, dxfattribs={"layer": "L"})
    spline = msp.add_spline(fit_points=[(200, 0), (240, 0), (240, 40), (200, 40), (200, 0)], dxfattribs={"layer": "S"})
    spline.closed = True
    doc.saveas(d / "L.dxf")
    bow = ezdxf.new()
    bow.modelspace().add_lwpolyline([(0, 0), (10, 10), (10, 0), (0, 10)], close=True)
    bow.saveas(d / "bow.dxf")
    opened = ezdxf.new()
    opened.modelspace().add_lwpolyline([(0, 0), (10, 10), (10, 0)])
    opened.saveas(d / "open.dxf")
    # SVG: 100 mm wide, viewBox 10 user units (1 unit = 10 mm); y points down in SVG
    (d / "L.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" '
                             'viewBox="0 0 10 10"><path d="M 1 1 L 9 1 L 9 4 L 4 4 L 4 9 L 1 9 Z"/>'
                             '<rect x="1.5" y="1.5" width="1" height="1"/></svg>')
    (d / "washer.wkt").write_text(WASHER_MM.wkt)
    (d / "square.geojson").write_text(json.dumps({"type": "Feature", "geometry": {
        "type": "Polygon", "coordinates": [[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]]}}))
    # URDF: the library's parallel-jaw (opening 0.12, fingers 0.02 x 0.10, palm 0.02 thick) as a
    # palm box, a box finger and a mesh finger on two prismatic joints (the right one mimics)
    trimesh.creation.box([0.02, 0.10, 0.04]).export(d / "finger.obj")
    (d / "hand.urdf").write_text(two_finger(right=mesh("finger.obj"), right_element="visual"))
    return d


# ------------------------------------------------------------------ meshes
def test_mesh_part_silhouette_section_and_mass(files):
    s = compose_scene(f"{files}/L.stl:units=mm", "parallel-jaw", "gravity")
    assert s.source["object"]["stable_pose"] == 0 and len(s.polygon) == 6 and not s.holes
    assert _region(s).area == pytest.approx(3.9e-3, rel=1e-12)
    # the most probable rest is flat: the footprint is the L itself (up to a mirror for the other face)
    assert any(_same(_region(s), shapely.affinity.scale(_centred_m(L_MM), sx, 1, origin=(0, 0)), 1e-12)
               for sx in (1, -1))
    assert s.mass == pytest.approx(7.8e-5 * 1000.0, rel=1e-9)  # volume x the default density
    probs = [s.source["object"]["probability"]] + [a["probability"] for a in s.source["object"]["stable_poses"]]
    assert probs == sorted(probs, reverse=True) and 0 < sum(probs) <= 1 + 1e-9
    sec = compose_scene(f"{files}/L.stl:units=mm,section_height=0.01,density=1200", "parallel-jaw")
    assert _region(sec).area == pytest.approx(3.9e-3, rel=1e-9) and sec.mass == pytest.approx(0.0936, rel=1e-9)
    assert compose_scene(f"{files}/L.stl:units=mm,mass=0.5", "parallel-jaw").mass == 0.5
    edge = compose_scene(f"{files}/L.stl:units=mm,stable_pose=3", "parallel-jaw")
    assert _region(edge).area < 3.9e-3  # lying on a side: a 20 mm wide strip


def test_mesh_washer_has_its_hole(files):
    s = compose_scene(f"{files}/washer.stl:units=mm,section_height=0.002,max_vertices=0", "parallel-jaw")
    assert len(s.holes) == 1 and s.original is None
    # the rest pose may turn the washer about the vertical: compare what does not turn
    assert _region(s).area == pytest.approx(WASHER_MM.area * 1e-6, rel=1e-6)  # STL stores float32
    np.testing.assert_allclose(np.hypot(*s.local_polygon.T), 0.030, rtol=1e-6)
    np.testing.assert_allclose(np.hypot(*s.local_holes[0].T), 0.012, rtol=1e-6)
    assert len(s.polygon) == len(WASHER_MM.exterior.coords) - 1
    silhouette = compose_scene(f"{files}/washer.stl:units=mm,max_vertices=0", "parallel-jaw")
    assert len(silhouette.holes) == 1 and _region(silhouette).area == pytest.approx(WASHER_MM.area * 1e-6, rel=1e-6)
    flipped = silhouette.source["object"]["stable_poses"][0]  # the other face: a washer again
    shape = flipped["polygons"][0]
    assert len(shape["holes"]) == 1 and shapely.Polygon(shape["polygon"], shape["holes"]).is_valid


def test_mesh_units_warning_and_gripper_mesh(files, capsys):
    compose_scene(f"{files}/L.stl", "parallel-jaw")  # 80 m across in metres
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ebcage: warning: object") and "80 m across with units=m" in err
    assert "units=mm|cm|m|in" in err
    g = compose_scene("hex", f"{files}/L.stl:units=mm,height=0.01")
    assert len(g.gripper) == 1 and shapely.Polygon(g.gripper[0]).area == pytest.approx(3.9e-3, rel=1e-9)


@pytest.mark.parametrize("spec, error, words", [
    ("nope.stl", SceneError, "no such file"),
    ("corrupt.stl", SceneError, "corrupt"),
    ("open.stl:units=mm", GeometryError, "not closed"),
    ("L.stl:units=mm,section_height=0.05", GeometryError, "above the part"),
    ("L.stl:units=mm,stable_pose=40", SceneError, "stable pose"),
    ("L.stl:unit=mm", ParameterError, "did you mean 'units'"),
    ("L.stl:units=mm,density=1,mass=1", SceneError, "density or mass"),
])
def test_bad_mesh_parts(files, spec, error, words):
    with pytest.raises(error, match=words):
        compose_scene(f"{files}/{spec}", "parallel-jaw")


# ----------------------------------------------------------------- outlines
def test_dxf_outline_with_hole_and_spline(files):
    s = compose_scene(f"{files}/L.dxf:layer=L", "parallel-jaw")
    assert s.source["object"]["units"] == "mm" and len(s.holes) == 1
    tol = s.source["object"]["tolerance"]
    exact = L_MM.difference(shapely.Point(15, 15).buffer(5, 256))
    exact = shapely.affinity.scale(exact, 1e-3, 1e-3, origin=(0, 0))
    # back in the drawing's frame: the straight shell is exact, so its corner goes back to (0, 0)
    placed = shapely.affinity.translate(_region(s), *(-s.polygon.min(axis=0)))
    assert _same(shapely.Polygon(placed.exterior), shapely.Polygon(exact.exterior), 1e-15)
    # the flattened circle is within the stated tolerance of the drawing, and outside the true circle
    assert abs(placed.area - exact.area) <= 2 * np.pi * 5e-3 * tol * 2.5
    assert exact.buffer(1e-12).covers(placed)
    spline = compose_scene(f"{files}/L.dxf:layer=S", "parallel-jaw")
    curve = next(e for e in ezdxf.readfile(files / "L.dxf").modelspace() if e.dxftype() == "SPLINE")
    fine = np.array([(v.x, v.y) for v in ezdxf.path.make_path(curve).flattening(distance=1e-6)]) * 1e-3
    ref = _centred_m(shapely.Polygon(fine * 1e3))
    got = _region(spline)
    assert len(spline.polygon) > 8 and got.area < ref.area  # moved inside the curve
    assert _same(got, ref, 2.5 * tol)
    with pytest.raises(GeometryError, match="separate outlines"):
        compose_scene(f"{files}/L.dxf", "parallel-jaw")  # both layers: two parts
    assert len(compose_scene("hex", f"{files}/L.dxf").gripper) == 2  # a gripper takes every outline


def test_bad_dxf(files):
    with pytest.raises(GeometryError, match="self-intersecting"):
        compose_scene(f"{files}/bow.dxf", "parallel-jaw")
    with pytest.raises(GeometryError, match="open chain"):
        compose_scene(f"{files}/open.dxf", "parallel-jaw")
    with pytest.raises(GeometryError, match="no closed outline on layer"):
        compose_scene(f"{files}/L.dxf:layer=NOPE", "parallel-jaw")


def test_svg_viewbox_in_mm(files):
    s = compose_scene(f"{files}/L.svg", "parallel-jaw")
    # L of 80 x 80 mm (1 user unit = 10 mm), a 10 mm square hole; y flipped
    expect = shapely.Polygon([(10, -10), (90, -10), (90, -40), (40, -40), (40, -90), (10, -90)],
                             [[(15, -15), (25, -15), (25, -25), (15, -25)]])
    # to 1e-7 m: svgelements' mm-to-px constant agrees with 96/25.4 to about 1e-6
    assert len(s.holes) == 1 and _same(_region(s), _centred_m(expect), 1e-7)


def test_wkt_geojson_and_shapely(files):
    w = compose_scene(f"{files}/washer.wkt:units=mm,max_vertices=0", "parallel-jaw")
    assert _same(_region(w), _centred_m(WASHER_MM), 1e-12)
    g = compose_scene(f"{files}/square.geojson:units=cm,mass=2", "parallel-jaw")
    assert _region(g).area == pytest.approx(16e-4) and g.mass == 2
    fingers = shapely.MultiPolygon([shapely.box(-0.08, -0.05, -0.06, 0.05), shapely.box(0.06, -0.05, 0.08, 0.05)])
    s = compose_scene(shapely.Point(0, 0).buffer(0.03), fingers)
    assert len(s.gripper) == 2


# --------------------------------------------------------------------- URDF
def test_urdf_gripper_matches_the_library_gripper(files):
    s = compose_scene("hex", f"{files}/hand.urdf:opening=0.12,height=0.01", "gravity")
    ref = library.compose_scene("hex", "parallel-jaw:opening=0.12", "gravity")
    assert len(s.gripper) == 3
    for g in s.gripper:  # each URDF polygon is one of the library's, to rounding
        assert min(shapely.Polygon(g).symmetric_difference(shapely.Polygon(r)).area for r in ref.gripper) < 1e-15
    assert s.source["gripper"]["joints"]["left_slide"] == pytest.approx(0.06, abs=1e-15)
    by_joint = compose_scene("hex", f"{files}/hand.urdf:left_slide=0.06,height=0.01")
    np.testing.assert_allclose(np.concatenate(by_joint.gripper), np.concatenate(s.gripper), atol=1e-15)
    projected = compose_scene("hex", f"{files}/hand.urdf:opening=0.12")  # no height: projection
    assert sum(shapely.Polygon(g).area for g in projected.gripper) == pytest.approx(
        sum(shapely.Polygon(g).area for g in ref.gripper), rel=1e-9)


@pytest.mark.slow
def test_urdf_gripper_gives_the_library_cages(files):
    s = compose_scene("hex", f"{files}/hand.urdf:opening=0.12,height=0.01", "gravity")
    ref = library.compose_scene("hex", "parallel-jaw:opening=0.12", "gravity")
    a = ebcage.synthesize(s, samples=8_000, seed=0)
    b = ebcage.synthesize(ref, samples=8_000, seed=0)
    assert a.cages and len(a.cages) == len(b.cages)
    for ca, cb in zip(a.cages, b.cages):
        assert ca.energy == pytest.approx(cb.energy, rel=1e-9)
        np.testing.assert_allclose(ca.pose, cb.pose, atol=1e-9)


@pytest.mark.parametrize("spec, words", [
    ("hand.urdf:gripper_joint=0.02", "unknown key 'gripper_joint'"),
    ("hand.urdf:opening=0.5", "out of reach"),
    ("hand.urdf:right_slide=0.01", "mimic"),
    ("hand.urdf:left_slide=0.2", "outside its limits"),
    ("hand.urdf:height=0.5", "no link reaches the plane x,y, section at offset 0.5"),
])
def test_bad_urdf(files, spec, words):
    with pytest.raises(EbcageError, match=words):
        compose_scene("hex", f"{files}/{spec}")


# --------------------------------------------------- compose, scene files
def test_compose_scene_library_specs_are_the_library():
    a = compose_scene("L:size=0.08", "parallel-jaw:opening=0.1", "push:direction=0,1")
    b = library.compose_scene("L:size=0.08", "parallel-jaw:opening=0.1", "push:direction=0,1")
    assert a.to_dict() == b.to_dict()
    with pytest.raises(ParameterError, match="unknown gripper"):
        compose_scene("hex", "no-such-gripper")


def test_scene_file_references_are_relative_to_the_file(files, tmp_path, monkeypatch):
    sub = tmp_path / "scenes"
    sub.mkdir()
    (sub / "part.stl").write_bytes((files / "L.stl").read_bytes())
    scene_file = sub / "s.json"
    scene_file.write_text(json.dumps({"name": "mine", "object": {"file": "part.stl", "units": "mm"},
                                      "gripper": {"file": str(files / "hand.urdf"), "opening": 0.12,
                                                  "height": 0.01},
                                      "potential": {"kind": "gravity"}}))
    monkeypatch.chdir(tmp_path)
    s = load_scene(scene_file)
    assert s.name == "mine" and s.potential.kind == "gravity" and len(s.gripper) == 3
    with pytest.raises(SceneError, match="ebcage.importing.load_scene"):
        ebcage.Scene.from_json(scene_file)
    # the self-contained form reads back as a plain scene, identical
    again = ebcage.Scene.from_dict(json.loads(json.dumps(s.to_dict())))
    assert again.to_dict() == s.to_dict()


def test_repr_is_short_and_notebook_figure(files):
    s = compose_scene(f"{files}/washer.stl:units=mm", "parallel-jaw")
    assert len(repr(s)) < 200 and "hole" in repr(s)
    png = s._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------- CLI
def _cli(*args, cwd=None):
    """The command in this process (``ebcage.cli.main``): its status, outputs and stderr; the
    missing-file refusal of ``test_cli_bad_files_one_line_exit_2`` runs the real process."""
    return call(*args, cwd=cwd)


def test_cli_import_and_show(files, tmp_path):
    out = tmp_path / "scene.json"
    r = _cli("import", f"{files}/L.stl:units=mm", f"{files}/hand.urdf:opening=0.12,height=0.01",
             "--potential", "gravity", "--out", str(out), "--plot", str(tmp_path / "p.png"))
    assert r.returncode == 0, r.stderr
    s = ebcage.Scene.from_json(out)  # self-contained
    assert len(s.gripper) == 3 and _region(s).area == pytest.approx(3.9e-3)
    r = _cli("show", str(out), "--out", str(tmp_path / "show.png"))
    assert r.returncode == 0 and (tmp_path / "show.png").stat().st_size > 10_000
    r = _cli("show", "--object", f"{files}/washer.stl:units=mm", "--gripper", "parallel-jaw",
             "--out", str(tmp_path / "w.png"))
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("part, gripper, words", [
    ("nope.stl", "parallel-jaw", "no such file"),
    ("corrupt.stl", "parallel-jaw", "corrupt"),
    ("open.dxf", "parallel-jaw", "open chain"),
    ("bow.dxf", "parallel-jaw", "self-intersecting"),
    ("hex", "hand.urdf:gripper_joint=0.1", "unknown key"),
    ("open.stl:units=mm", "parallel-jaw", "stable poses"),
    ("L.stl:units=mm,section_height=0.05", "parallel-jaw", "above the part"),
])
def test_cli_bad_files_one_line_exit_2(files, tmp_path, part, gripper, words):
    part = part if part == "hex" else f"{files}/{part}"
    gripper = gripper if gripper == "parallel-jaw" else f"{files}/{gripper}"
    r = (run if part.endswith("nope.stl") else _cli)("show", "--object", part, "--gripper", gripper,
                                                     "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2 and words in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "x.png").exists()


def test_no_warning_for_plausible_sizes(files):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compose_scene(f"{files}/L.stl:units=mm", "parallel-jaw")
