"""Scene inputs are strict and explicit: unknown keys, a missing potential, Potential's own checks,
overflow and number types (issue 11, "Inputs: strict and explicit")."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from ebcage.errors import EbcageError, GeometryError, SceneError
from ebcage.library import compose_scene, scenes
from ebcage.scene import Potential, Scene

SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
JAW = [[-1.0, -1.0], [2.0, -1.0], [2.0, -0.5], [-1.0, -0.5]]


def base() -> dict:
    return {"name": "box", "object": {"polygon": copy.deepcopy(SQUARE), "mass": 1.0},
            "gripper": {"polygons": [copy.deepcopy(JAW)]},
            "potential": {"kind": "push", "direction": [0, 1], "force": 5}}


def edited(path, value, delete=False):
    d = base()
    *head, last = path
    node = d
    for k in head:
        node = node[k]
    if delete:
        del node[last]
    else:
        node[last] = value
    return d


# (description, scene dict, words the one-line message must contain)
BAD = [
    ("misspelt force", edited(("potential", "froce"), 5), ["unknown key 'froce'", "did you mean 'force'?"]),
    ("misspelt kind key", {**base(), "potential": {"kidn": "none"}}, ["potential.kind"]),
    ("unknown top-level key", edited(("potenital",), {"kind": "none"}), ["unknown key 'potenital'", "'potential'"]),
    ("misspelt name", edited(("nmae",), "x"), ["unknown key 'nmae'", "'name'"]),
    ("misspelt mass", edited(("object", "mas"), 2.0), ["object", "unknown key 'mas'", "'mass'"]),
    ("misspelt holes", edited(("object", "hole"), []), ["unknown key 'hole'", "'holes'"]),
    ("misspelt polygons", {**base(), "gripper": {"polygons": [JAW], "polygon": JAW}}, ["gripper", "'polygon'"]),
    ("gripper polygon dict key", edited(("gripper", "polygons"), [{"polygon": JAW, "hoels": []}]),
     ["gripper.polygons[0]", "unknown key 'hoels'", "'holes'"]),
    ("gravity with force", {**base(), "potential": {"kind": "gravity", "force": 2}}, ["unknown key 'force'"]),
    ("misspelt g", {**base(), "potential": {"kind": "gravity", "gg": 2}}, ["unknown key 'gg'", "'g'"]),
    ("none with direction", {**base(), "potential": {"kind": "none", "direction": [0, 1]}},
     ["unknown key 'direction'"]),
    ("misspelt friction", edited(("potential",), {"kind": "push", "direction": [0, 1], "fricton": 0.3}),
     ["unknown key 'fricton'", "'friction'"]),
    ("original key", {**base(), "original": {"object": {"polygon": SQUARE}, "gripper": {"polygons": [JAW]},
                                           "extra": 1}}, ["original", "unknown key 'extra'"]),
    ("missing potential", edited(("potential",), None, delete=True),
     ["potential is missing", '"potential": {"kind": "none"}']),
    ("unknown kind", {**base(), "potential": {"kind": "gravty"}}, ["potential.kind", "'gravity'"]),
    ("zero direction", {**base(), "potential": {"kind": "push", "direction": [0, 0]}}, ["potential.direction"]),
    ("negative force", {**base(), "potential": {"kind": "push", "direction": [0, 1], "force": -1}},
     ["potential.force", "positive"]),
    ("nan g", {**base(), "potential": {"kind": "gravity", "g": float("nan")}}, ["potential.g", "finite"]),
    ("huge mass", {**base(), "object": {"polygon": SQUARE, "mass": 1e308}, "potential": {"kind": "gravity"}},
     ["gradient", "finite"]),
    ("boolean coordinate", edited(("object", "polygon"), [[0, 0], [True, 0], [1, 1], [0, 1]]),
     ["object.polygon", "true/false"]),
    ("401-digit coordinate", edited(("object", "polygon"), [[0, 0], [10 ** 400, 0], [1, 1], [0, 1]]),
     ["object.polygon", "too large"]),
    ("huge coordinates", edited(("object", "polygon"), [[0, 0], [1e200, 0], [1e200, 1e200], [0, 1e200]]),
     ["too large"]),
    ("boolean mass", edited(("object", "mass"), True), ["object.mass", "number"]),
    ("string name", edited(("name",), 3), ["name"]),
]


@pytest.mark.parametrize("what, d, words", BAD, ids=[b[0] for b in BAD])
def test_bad_scene_dict_is_refused_naming_the_fault(what, d, words):
    with pytest.raises(SceneError) as e:
        Scene.from_dict(d)
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (what, msg)


def test_every_key_the_format_writes_is_read_back():
    """to_dict of scenes using every optional key (holes, gripper holes, reference, original,
    source, friction) reads back without complaint and identically."""
    washer = {"polygon": [[-2, -2], [2, -2], [2, 2], [-2, 2]], "holes": [[[-1, -1], [1, -1], [1, 1], [-1, 1]]]}
    from ebcage.importing import compose_scene as import_compose
    cases = [scenes.load(n) for n in scenes.names()]
    cases += [import_compose(washer, "parallel-jaw", "push:direction=1,1,friction=0.3,gripper_mass=0.2")]
    ring = {"polygon": [[-3, -3], [3, -3], [3, 3], [-3, 3]],
            "holes": [[[-2.5, -2.5], [2.5, -2.5], [2.5, 2.5], [-2.5, 2.5]]]}
    cases += [Scene.from_dict({"name": "r", "object": {"polygon": SQUARE, "reference": [0.5, 0.4]},
                               "gripper": {"polygons": [ring, JAW]}, "potential": {"kind": "none"},
                               "original": {"object": {"polygon": SQUARE}, "gripper": {"polygons": [ring, JAW]}},
                               "source": {"from": "test"}})]
    for s in cases:
        d = s.to_dict()
        back = Scene.from_dict(d)
        assert back.to_dict() == d
        assert back.gradient() == s.gradient()


@pytest.mark.parametrize("kwargs, words", [
    (dict(kind="push", direction=(0, 0)), ["potential.direction", "non-zero"]),
    (dict(kind="push", direction=(1, 2, 3)), ["potential.direction"]),
    (dict(kind="push", direction="up"), ["potential.direction"]),
    (dict(kind="gravity", g=float("nan")), ["potential.g", "finite"]),
    (dict(kind="gravity", g=-9.81), ["potential.g", "positive"]),
    (dict(kind="gravity", g=0), ["potential.g", "positive"]),
    (dict(kind="push", force=-1.0), ["potential.force", "positive"]),
    (dict(kind="push", force=float("inf")), ["potential.force", "finite"]),
    (dict(kind="push", friction=-0.3), ["potential.friction", "positive"]),
    (dict(kind="push", friction=0.3, gripper_mass=-1), ["potential.gripper_mass", "non-negative"]),
    (dict(kind="push", gripper_mass=1.0), ["potential.gripper_mass", "potential.friction"]),
    (dict(kind="gravty"), ["potential.kind", "did you mean 'gravity'?"]),
    (dict(kind="push", direction=(True, 0)), ["potential.direction"]),
])
def test_potential_constructor_runs_the_json_checks(kwargs, words):
    with pytest.raises(SceneError) as e:
        Potential(**kwargs)
    for w in words:
        assert w in str(e.value)


def test_potential_constructor_normalises_and_honours_friction():
    assert Potential("push", direction=(0, 2)).direction == (0.0, 1.0)
    assert Potential("push", direction=np.array([3.0, 4.0])).direction == pytest.approx((0.6, 0.8), abs=1e-15)
    # the same potential from Python, JSON and a spec: F = mu (m_O + m_G) g with the scene's mass
    mu, m_g, g, m_o = 0.3, 0.5, 9.81, 2.0
    py = Potential("push", direction=(0, 1), friction=mu, gripper_mass=m_g, g=g)
    scene = compose_scene("hex", "parallel-jaw", "none")
    scene = Scene(scene.polygon, scene.gripper, py, mass=m_o)
    expected = mu * (m_o + m_g) * g
    assert scene.gradient() == (0.0, expected) and scene.potential.force == expected
    js = Scene.from_dict({**scene.to_dict(), "potential": {"kind": "push", "direction": [0, 1], "friction": mu,
                                                           "gripper_mass": m_g}})
    assert js.gradient() == scene.gradient()
    assert Scene.from_dict(scene.to_dict()).gradient() == scene.gradient()  # round trip
    assert py.gradient(1.0) == (0.0, mu * (1.0 + m_g) * g)
    with pytest.raises(SceneError, match="contradicts"):
        Scene.from_dict({**scene.to_dict(), "potential": {"kind": "push", "direction": [0, 1], "friction": mu,
                                                          "force": 1.0}})


def test_numpy_scalars_are_numbers():
    d = base()
    d["object"]["mass"] = np.int64(2)
    d["object"]["polygon"] = [[np.float32(x), np.int64(y)] for x, y in SQUARE]
    d["potential"] = {"kind": "push", "direction": [np.float32(0), np.int32(1)], "force": np.float64(2)}
    s = Scene.from_dict(d)
    assert s.mass == 2.0 and isinstance(s.mass, float) and s.gradient() == (0.0, 2.0)
    assert Potential("gravity", g=np.float32(9.5)).g == 9.5


@pytest.mark.parametrize("offset", [1e7, 1e9, -3e8])
def test_a_valid_scene_far_from_the_origin_is_accepted(offset):
    """Areas are computed relative to a local origin: a gripper offset by 1e7 keeps its area."""
    s = compose_scene("hex", "parallel-jaw", "gravity")
    far = Scene(s.polygon + offset, tuple(g + offset for g in s.gripper), s.potential, s.mass)
    assert far.rho == pytest.approx(s.rho, rel=1e-6)
    for a, b in zip(far.gripper, s.gripper):
        assert np.allclose(a - offset, b, atol=1e-6 * abs(offset) * 1e-6 + 1e-8)


def test_tiny_and_huge_valid_scales_are_accepted_and_flat_ones_refused():
    for k in (1e-9, 1e9, 1e100):
        s = Scene(np.array(SQUARE) * k, (np.array(JAW) * k,), Potential("none"))
        assert math.isclose(s.rho, math.sqrt(0.5) * k)
    with pytest.raises(GeometryError):
        Scene(np.array([[0, 0], [1, 0], [2, 1e-14]]) + 1e7, (np.array(JAW),), Potential("none"))


def test_errors_are_ebcage_errors_for_non_mapping_levels():
    for bad in (None, [], "x", 3):
        with pytest.raises(EbcageError):
            Scene.from_dict(bad)
        with pytest.raises(EbcageError):
            Scene.from_dict({**base(), "object": bad})
        with pytest.raises(EbcageError):
            Scene.from_dict({**base(), "potential": bad})


def test_a_scene_file_with_file_references_refuses_unknown_keys(tmp_path):
    from ebcage.importing import load_scene
    outline = tmp_path / "part.wkt"
    outline.write_text("POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))")
    path = tmp_path / "s.json"
    path.write_text('{"object": {"file": "part.wkt"}, "gripper": {"polygons": [%s]}, '
                    '"potential": {"kind": "none"}, "potental": 1}' % JAW)
    with pytest.raises(SceneError, match=r"unknown key 'potental' \(did you mean 'potential'\?\)"):
        load_scene(path)
