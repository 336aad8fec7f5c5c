"""The gripper/part/potential library: valid scenes, published dimensions, spec parsing,
the friction force model, and two end-to-end syntheses."""
import math
import re

import numpy as np
import pytest
from shapely.geometry import Polygon

import ebcage
from ebcage import library as L
from ebcage.errors import ParameterError
from ebcage.geometry import area_centroid, signed_area, validate_polygon

MM = 1e-3


def bbox(poly):
    return np.ptp(np.asarray(poly), axis=0)


# ------------------------------------------------------------ every built-in is valid
@pytest.mark.parametrize("name", L.gripper_names())
def test_every_gripper_gives_a_valid_scene(name):
    polys = L.parse_gripper_spec(name)
    assert isinstance(polys, tuple) and len(polys) >= 2
    for p in polys:
        assert p.shape[1] == 2 and signed_area(p) > 0  # counter-clockwise
        assert np.array_equal(validate_polygon(p), p)  # already normalised
    s = L.compose_scene("hex", name, "push:direction=0,1")
    assert isinstance(s, ebcage.Scene) and len(s.gripper) == len(polys)
    assert s.potential.kind == "push" and s.potential.direction == (0.0, 1.0)


@pytest.mark.parametrize("name", L.part_names())
def test_every_part_gives_a_valid_scene(name):
    poly, mass = L.parse_part_spec(name)
    assert np.array_equal(validate_polygon(poly), poly)
    assert area_centroid(poly) == pytest.approx([0.0, 0.0], abs=1e-12)
    assert mass > 0
    s = L.compose_scene(name, "parallel-jaw", "gravity")
    assert s.mass == mass and s.centroid == pytest.approx([0, 0], abs=1e-12)


def test_registries_and_listing():
    assert L.gripper_names() == ["parallel-jaw", "zymark", "barrett", "four-disc", "yumi"]
    assert set(L.part_names()) == {"rect1", "rect2", "rect3", "tri1", "tri2", "tri3", "ellip1", "ellip2",
                                   "ellip3", "hex", "L", "T", "star", "hook", "random"}
    text = L.list_library()
    for name, fn in list(L.GRIPPERS.items()) + list(L.PARTS.items()):
        assert name in text
        for p in fn.params:
            assert p.name in text
    assert "friction" in text and "gravity" in text


# ------------------------------------------------------------------- part dimensions
@pytest.mark.parametrize("name,w,h,mass", [("rect1", 90, 90, 0.8374), ("rect2", 89.91, 112.58, 1.045),
                                           ("rect3", 135.01, 89.94, 1.2508)])
def test_mit_rectangles(name, w, h, mass):
    poly, m = L.parse_part_spec(name)
    assert len(poly) == 4 and bbox(poly) == pytest.approx([w * MM, h * MM], abs=1e-12)
    assert m == mass


@pytest.mark.parametrize("name,a,b,mass", [("tri1", 125.87, 125.90, 0.8028), ("tri2", 125.87, 151.00, 0.9826),
                                           ("tri3", 125.61, 176.5, 1.1326)])
def test_mit_right_triangles(name, a, b, mass):
    poly, m = L.parse_part_spec(name)
    assert len(poly) == 3 and m == mass
    legs = sorted(np.hypot(*(np.roll(poly, -1, 0) - poly).T))[:2]
    assert legs == pytest.approx(sorted([a * MM, b * MM]), abs=1e-12)
    # the right angle is at the vertex with the smallest x and y, legs along the axes
    corner = poly[np.argmin(poly.sum(1))]
    assert corner == pytest.approx([-a * MM / 3, -b * MM / 3], abs=1e-12)
    assert abs(signed_area(poly)) == pytest.approx(a * b * MM * MM / 2, rel=1e-12)


def test_mit_hexagon():
    poly, m = L.parse_part_spec("hex")
    assert len(poly) == 6 and m == 0.9827
    assert np.hypot(*poly.T) == pytest.approx(np.full(6, 60.5 * MM), abs=1e-12)
    assert bbox(poly) == pytest.approx([121 * MM, math.sqrt(3) * 60.5 * MM], abs=1e-12)


@pytest.mark.parametrize("name,w,h", [("ellip1", 105, 105), ("ellip2", 105, 130.89), ("ellip3", 105, 157)])
def test_mit_ellipses_and_their_assumed_density(name, w, h):
    poly, m = L.parse_part_spec(name)
    assert len(poly) == L.ELLIPSE_SIDES == 64
    assert bbox(poly) == pytest.approx([w * MM, h * MM], abs=1e-12)
    # vertices on the ellipse
    assert (poly[:, 0] / (w * MM / 2)) ** 2 + (poly[:, 1] / (h * MM / 2)) ** 2 == pytest.approx(np.ones(64))
    assert m == pytest.approx(L.AREAL_DENSITY * math.pi * w * h * MM * MM / 4, rel=1e-12)
    assert L.AREAL_DENSITY == pytest.approx(0.8374 / 0.09 ** 2)


def test_mit_masses_share_one_areal_density():
    # the published masses agree with rect1's density within 2 %: the ellipse assumption is sane
    for name, (_, _, mass) in L.MIT_PARTS.items():
        if mass is not None:
            poly, m = L.parse_part_spec(name)
            assert m / abs(signed_area(poly)) == pytest.approx(L.AREAL_DENSITY, rel=0.02), name


def test_nonconvex_parts_have_their_parameters():
    poly, m = L.parse_part_spec("L:size=0.08")
    assert len(poly) == 6 and bbox(poly) == pytest.approx([0.08, 0.08])
    assert m == pytest.approx(L.AREAL_DENSITY * (2 * 0.08 * 0.03 - 0.03 ** 2))
    poly, m = L.parse_part_spec("L:size=0.1,thickness=0.02,density=50")
    assert m == pytest.approx(50 * (2 * 0.1 * 0.02 - 0.02 ** 2))
    assert len(L.parse_part_spec("T")[0]) == 8
    poly, _ = L.parse_part_spec("star:points=7,outer_radius=0.04,inner_radius=0.02")
    assert len(poly) == 14 and np.hypot(*poly.T).max() == pytest.approx(0.04, rel=1e-6)
    poly, _ = L.parse_part_spec("hook:length=0.12,width=0.06,tip=0.04,thickness=0.01")
    assert len(poly) == 8 and bbox(poly) == pytest.approx([0.06, 0.12])
    for spec in ("L", "T", "star", "hook", "random"):  # genuinely non-convex
        poly = L.parse_part_spec(spec)[0]
        assert Polygon(poly).convex_hull.area > Polygon(poly).area * (1 + 1e-6), spec


def test_random_polygons_are_simple_reproducible_and_seeded():
    a, ma = L.parse_part_spec("random:seed=3,n=12")
    b, mb = L.random_polygon(seed=3, n=12)
    assert np.array_equal(a, b) and ma == mb and len(a) == 12
    assert not np.array_equal(a, L.parse_part_spec("random:seed=4,n=12")[0])
    for seed in range(40):
        for n in (3, 4, 5, 9, 30, 200):
            poly, m = L.random_polygon(seed=seed, n=n, irregularity=0.9)
            assert len(validate_polygon(poly)) == n and m > 0  # validate_polygon rejects non-simple


# ---------------------------------------------------------------- gripper dimensions
def test_parallel_jaw_dimensions():
    palm, left, right = L.parse_gripper_spec("parallel-jaw:opening=0.12,finger_length=0.05")
    assert right[:, 0].min() - left[:, 0].max() == pytest.approx(0.12)
    assert bbox(left) == pytest.approx([0.02, 0.05]) and bbox(right) == pytest.approx([0.02, 0.05])
    assert palm[:, 1].max() == pytest.approx(left[:, 1].min())  # fingers stand on the palm
    assert bbox(palm) == pytest.approx([0.16, 0.02])
    assert left[:, 1].max() == pytest.approx(0.025)  # origin mid-pocket, fingers towards +y


def test_zymark_pads_narrow_the_mouth():
    palm, left, right, lpad, rpad = L.zymark()
    assert right[:, 0].min() - left[:, 0].max() == pytest.approx(0.12)
    assert rpad[:, 0].min() - lpad[:, 0].max() == pytest.approx(0.12 - 2 * 0.015)
    assert lpad[:, 1].max() == pytest.approx(left[:, 1].max())  # pads at the finger tips
    assert bbox(lpad) == pytest.approx([0.015, 0.015])


def test_barrett_links_and_angles():
    g = L.barrett(proximal_length=0.07, distal_length=0.05, proximal_angle=10.0, distal_angle=30.0)
    assert len(g) == 13
    base, joint = g[1].mean(0), g[3].mean(0)  # knuckle centres (regular 12-gons)
    assert np.hypot(*(joint - base)) == pytest.approx(0.07)
    # proximal link of F1 (left) leans 10 degrees inwards (towards +x) from +y
    d = (joint - base) / 0.07
    assert math.degrees(math.atan2(d[0], d[1])) == pytest.approx(10.0)
    for link, length in ((g[2], 0.07), (g[4], 0.05)):
        sides = np.hypot(*(np.roll(link, -1, 0) - link).T)
        assert sorted(sides) == pytest.approx([0.02, 0.02, length, length])
    # F2 mirrors F1
    assert g[7].mean(0) == pytest.approx(joint * [-1, 1])


def test_four_disc_geometry():
    discs = L.parse_gripper_spec("four-disc:disc_radius=0.02,ring_radius=0.085")
    assert len(discs) == 4 and all(len(d) == 32 for d in discs)
    for d in discs:
        c = d.mean(0)
        assert np.hypot(*c) == pytest.approx(0.085) and np.hypot(*(d - c).T) == pytest.approx(np.full(32, 0.02))
    assert len(L.four_disc(sides=64)[0]) == 64


def test_yumi_footprint_and_travel_limits():
    for travel in (0.0, 0.01, 0.025):
        left, right = L.yumi(travel=travel)
        for f in (left, right):
            assert bbox(f) == pytest.approx([10.9 * MM, 21.2 * MM], abs=1e-12)
        assert right[:, 0].min() == pytest.approx(travel) and left[:, 0].max() == pytest.approx(-travel)
    assert L.parse_gripper_spec("yumi:travel=0.025")[1][:, 0].min() == pytest.approx(0.025)
    for bad in (-0.001, 0.0251, 0.05):
        with pytest.raises(ParameterError, match="travel"):
            L.yumi(travel=bad)
        with pytest.raises(ParameterError, match="travel"):
            L.parse_gripper_spec(f"yumi:travel={bad}")


# --------------------------------------------------------------------- spec errors
@pytest.mark.parametrize("spec,bad", [
    ("gripper-of-doom", "gripper-of-doom"),
    ("parallel-jaw:widht=0.1", "widht"),
    ("parallel-jaw:opening=abc", "abc"),
    ("parallel-jaw:opening=-0.12", "opening"),
    ("parallel-jaw:opening=0", "opening"),
    ("parallel-jaw:opening=nan", "opening"),
    ("parallel-jaw:opening=0.1,opening=0.2", "opening"),
    ("parallel-jaw:opening", "opening"),
    ("parallel-jaw:", "parallel-jaw"),
    ("four-disc:sides=3.5", "sides"),
    ("four-disc:sides=4", "sides"),
    ("four-disc:disc_radius=0.1,ring_radius=0.05", "disc_radius"),
    ("zymark:pad_depth=0.07", "pad_depth"),
    ("barrett:distal_angle=200", "distal_angle"),
    ("yumi:travel=0.03", "travel"),
    ("", "empty"),
])
def test_gripper_spec_errors_name_the_problem(spec, bad):
    with pytest.raises(ParameterError, match=bad) as e:
        L.parse_gripper_spec(spec)
    assert isinstance(e.value, ValueError)


@pytest.mark.parametrize("spec,bad", [
    ("rect9", "rect9"),
    ("hex:size=2", "size"),
    ("L:size=x", "size"),
    ("L:size=0.02,thickness=0.03", "thickness"),
    ("random:n=2", "n must be in"),
    ("random:n=7.5", "n must be an integer"),
    ("random:seed=-1", "seed"),
    ("star:inner_radius=0.06", "inner_radius"),
    ("hook:tip=0.2", "tip"),
])
def test_part_spec_errors_name_the_problem(spec, bad):
    with pytest.raises(ParameterError, match=bad):
        L.parse_part_spec(spec)


def test_direct_calls_are_validated_too():
    with pytest.raises(ParameterError, match="opening"):
        L.parallel_jaw(opening=-0.1)
    with pytest.raises(ParameterError, match="finger_width"):
        L.parallel_jaw(finger_width="wide")
    with pytest.raises(ParameterError, match="bogus"):
        L.parallel_jaw(bogus=1)


# ---------------------------------------------------------------------- potentials
def test_potential_specs():
    p = L.parse_potential_spec("push:direction=0,1")
    assert (p.kind, p.direction, p.force) == ("push", (0.0, 1.0), 1.0)
    p = L.parse_potential_spec("push:direction=1,0,force=2")
    assert (p.direction, p.force) == ((1.0, 0.0), 2.0)
    p = L.parse_potential_spec("push:direction=3,4")
    assert p.direction == pytest.approx((0.6, 0.8))
    assert L.parse_potential_spec("push").direction == (0.0, 1.0)  # the library's nominal +y
    assert L.parse_potential_spec("gravity") == ebcage.Potential("gravity")
    assert L.parse_potential_spec("gravity:g=1.62").g == 1.62
    assert L.parse_potential_spec("none").kind == "none"


def test_friction_and_gripper_mass_give_the_push_force():
    p = L.parse_potential_spec("push:direction=0,1,friction=0.3,gripper_mass=0.5", object_mass=0.9827)
    assert p.force == pytest.approx(0.3 * (0.9827 + 0.5) * 9.81, rel=1e-12)
    assert (p.friction, p.gripper_mass) == (0.3, 0.5)
    assert L.parse_potential_spec("push:friction=0.2", object_mass=2.0).force == pytest.approx(0.2 * 2 * 9.81)
    assert L.parse_potential_spec("push:friction=0.2,gripper_mass=1,g=10", object_mass=2.0).force \
        == pytest.approx(0.2 * 3 * 10)
    # compose_scene feeds the part's own mass in, and the scene file keeps the model
    s = L.compose_scene("rect2", "parallel-jaw", "push:direction=0,1,friction=0.3,gripper_mass=0.5")
    assert s.potential.force == pytest.approx(0.3 * (1.045 + 0.5) * 9.81, rel=1e-12)
    assert s.gradient() == pytest.approx((0.0, s.potential.force))
    assert ebcage.Scene.from_dict(s.to_dict()).potential.force == pytest.approx(s.potential.force)


@pytest.mark.parametrize("spec,bad", [
    ("magnetism", "magnetism"),
    ("push:direction=0,0", "direction"),
    ("push:direction=1", "direction"),
    ("push:direction=1,2,3", "direction"),
    ("push:force=-1", "force"),
    ("push:force=1,friction=0.3", "force"),
    ("push:gripper_mass=0.5", "gripper_mass"),
    ("push:friction=-0.3", "friction"),
    ("push:friction=0.3,gripper_mass=-1", "gripper_mass"),
    ("push:speed=3", "speed"),
    ("gravity:g=0", "g must be > 0"),
    ("gravity:direction=0,1", "direction"),
    ("none:g=1", "unknown parameter 'g'"),
])
def test_potential_spec_errors(spec, bad):
    with pytest.raises(ParameterError, match=bad):
        L.parse_potential_spec(spec, object_mass=1.0)


def test_friction_needs_the_object_mass():
    with pytest.raises(ParameterError, match="object_mass"):
        L.parse_potential_spec("push:friction=0.3")


# ------------------------------------------------------------------- end to end
def test_four_discs_completely_cage_the_hexagon():
    r_disc, r_ring = 0.02, 0.085
    s = L.compose_scene("hex", f"four-disc:disc_radius={r_disc},ring_radius={r_ring}", "none")
    # why it is a cage: the hexagon spins freely at the centre (circumradius < r_ring - r_disc) but
    # its smallest width (across the flats) exceeds the gap between neighbouring discs
    assert 0.0605 < r_ring - r_disc
    assert math.sqrt(2) * r_ring - 2 * r_disc < math.sqrt(3) * 0.0605
    th = np.linspace(0, 2 * np.pi, 60)
    assert s.collision_free(np.column_stack([np.zeros(60), np.zeros(60), th])).all()
    res = ebcage.synthesize(s, samples=60_000, seed=0)
    assert res.best is not None and res.best.complete
    assert s.collision_free(np.array([res.best.pose]))[0]
    assert np.hypot(*res.best.pose[:2]) < r_ring


def test_parallel_jaw_pushing_the_L_gives_an_energy_bounded_cage():
    s = L.compose_scene("L:size=0.08", "parallel-jaw", "push:direction=0,1")
    res = ebcage.synthesize(s, samples=60_000, seed=0)
    finite = [c for c in res.cages if math.isfinite(c.energy) and c.energy > 0]
    assert finite
    best = max(finite, key=lambda c: c.energy)
    x, y, _ = best.pose
    # between the fingers, and the bound is below the exact escape energy's upper bound: the
    # part leaves by moving along +y until clear of the finger tips (y = +0.05), from
    # y to at most 0.05 + rho
    assert abs(x) < 0.06 and -0.05 < y < 0.05
    assert best.energy <= 1.0 * (0.05 + s.rho - y)


# ------------------------------------------------- docs written from the registry
def _sections(doc):
    """{section title: its lines} of a NumPy docstring (a title is underlined with dashes)."""
    lines = doc.splitlines()
    out, title = {}, None
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and line.strip() and set(lines[i + 1].strip()) == {"-"}:
            title = line.strip()
            out[title] = []
        elif title is not None and not (line.strip() and set(line.strip()) == {"-"}):
            out[title].append(line)
    return out


@pytest.mark.parametrize("name,fn", list(L.GRIPPERS.items()) + list(L.PARTS.items()))
def test_parameters_docstring_is_written_from_the_checks(name, fn):
    import inspect
    sig = inspect.signature(fn)
    sections = _sections(fn.__doc__)
    order = list(sections)
    if not fn.params:
        assert "Parameters" not in sections
        return
    # the source docstring has no Parameters section of its own: the generated one is the only one
    assert "Parameters" not in (fn.__wrapped__.__doc__ or "")
    assert order.index("Parameters") < order.index("Examples")
    entries = [line for line in sections["Parameters"] if line and not line.startswith(" ")]
    assert [e.split(" : ")[0] for e in entries] == list(sig.parameters)  # every parameter, in order
    text = "\n".join(sections["Parameters"])
    for p in fn.params:
        kind = "int" if p.integer else "float"
        assert f"{p.name} : {kind}" in text
        entry = text.split(f"{p.name} : {kind}\n", 1)[1].splitlines()[0]
        default = sig.parameters[p.name].default
        shown = f"{default:g}" if isinstance(default, float) else str(default)
        assert entry.rstrip(".").endswith(f"default {shown}")
        # the documented bound is the bound enforced: a value just past it is refused with that text
        if p.low is not None:
            assert p.range_text() in entry
            bad = p.low if p.low_open else p.low - 1
            with pytest.raises(ParameterError, match=f"{p.name} must be {re.escape(p.range_text())}"):
                fn(**{p.name: bad})
        if p.also:
            assert p.also in entry


def test_docs_table_is_the_registry_table():
    from pathlib import Path
    readme = (Path(__file__).resolve().parents[1] / "docs" / "how-to" / "library.md").read_text()
    begin = "<!-- library table: written by ebcage.library.markdown_table(); tests/test_library.py checks it -->\n"
    end = "<!-- end of library table -->"
    assert readme.count(begin) == 1 and readme.count(end) == 1
    table = readme.split(begin, 1)[1].split(end, 1)[0]
    assert table == L.markdown_table()
    for name, fn in list(L.GRIPPERS.items()) + list(L.PARTS.items()):  # every generator, every parameter
        row = next(line for line in table.splitlines() if line.startswith(f"| `{name}` |"))
        for p in fn.params:
            assert f"`{p.name}` " in row


def test_one_gravity_and_one_friction_rule():
    from ebcage import scene
    assert L.G is scene.G == 9.81
    assert L.push_force(0.3, 1.2, 0.4, 2.0) == scene.Potential.friction_force(0.3, 1.2, 0.4, 2.0)
    assert L.parse_potential_spec("gravity").g == scene.G


def test_with_param_replaces_or_appends():
    assert L.with_param("star", "points", 6.0, "part") == "star:points=6"
    assert L.with_param("star:points=5,outer_radius=0.06", "points", 7, "part") == "star:points=7,outer_radius=0.06"
    assert len(L.parse_part_spec(L.with_param("star:points=5", "points", 7.0, "part"))[0]) == 14
