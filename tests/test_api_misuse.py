"""Python API misuse: every public entry point raises an EbcageError subclass whose one-line
message names the bad argument (issue 11), never a plain TypeError/ValueError/AttributeError."""

from __future__ import annotations

import numpy as np
import pytest

import ebcage
from ebcage import escape, geometry, importing, library, options, pushing, sim
from ebcage.analysis import analyze
from ebcage.errors import EbcageError
from ebcage.results import Result
from ebcage.scene import Potential, Scene
from ebcage.synthesis import CageComplex

CUP = library.scenes.load("cup")
POSE = [0.0, 0.05, 0.0]
SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
JAW = [[-1.0, -1.0], [2.0, -1.0], [2.0, -0.5], [-1.0, -0.5]]
SMALL = dict(samples=3000, seed=0)


@pytest.fixture(scope="module")
def result() -> Result:
    return ebcage.synthesize(CUP, **SMALL)


def _opts(**kw):
    return lambda r: options.ComplexOptions(**kw)


def _synth(**kw):
    return lambda r: ebcage.synthesize(CUP, **{**SMALL, **kw})


def _scene(**kw):
    base = dict(polygon=SQUARE, gripper=(JAW,), potential=Potential("none"))
    return lambda r: Scene(**{**base, **kw})


def _dict(**kw):
    base = {"object": {"polygon": SQUARE}, "gripper": {"polygons": [JAW]}, "potential": {"kind": "none"}}
    return lambda r: Scene.from_dict({**base, **kw})


# (id, call taking the fixture result, word the message must contain: the argument's name)
CASES = [
    # options: every field, wrong type and out of range
    ("samples str", _opts(samples="100"), "samples"),
    ("samples float", _opts(samples=1.5), "samples"),
    ("samples zero", _opts(samples=0), "samples"),
    ("samples None", _opts(samples=None), "samples"),
    ("samples bool", _opts(samples=True), "samples"),
    ("seed str", _opts(seed="1"), "seed"),
    ("seed negative", _opts(seed=-1), "seed"),
    ("copies str", _opts(copies="2"), "copies"),
    ("copies negative", _opts(copies=-1), "copies"),
    ("lam zero", _opts(lam=0), "lam"),
    ("lam tiny", _opts(lam=1e-300), "lam"),
    ("lam str", _opts(lam="1"), "lam"),
    ("lam nan", _opts(lam=float("nan")), "lam"),
    ("eps negative", _opts(eps=-1.0), "eps"),
    ("eps str", _opts(eps="x"), "eps"),
    ("nu zero", _opts(nu=0), "nu"),
    ("nu above one", _opts(nu=1.5), "nu"),
    ("filtration unknown", _opts(filtration="sharpp"), "filtration"),
    ("filtration int", _opts(filtration=1), "filtration"),
    ("periodic str", _opts(periodic="yes"), "periodic"),
    ("threads None", _opts(threads=None), "threads"),
    ("threads huge", _opts(threads=99999999999), "threads"),
    ("threads negative", _opts(threads=-2), "threads"),
    ("max_memory zero", _opts(max_memory=0), "max_memory"),
    ("max_memory str", _opts(max_memory="1"), "max_memory"),
    ("region unknown", _opts(region="everywhere"), "region"),
    ("refine str", _opts(refine="1"), "refine"),
    ("refine_share above one", _opts(refine_share=2.0), "refine_share"),
    ("unknown option", lambda r: options.ComplexOptions.merge(None, {"smaples": 10}), "smaples"),
    # synthesize
    ("synthesize scene None", lambda r: ebcage.synthesize(None), "scene"),
    ("synthesize scene str", lambda r: ebcage.synthesize("cup"), "scene"),
    ("synthesize options dict", lambda r: ebcage.synthesize(CUP, {"samples": 10}), "options"),
    ("synthesize threshold str", _synth(threshold="0"), "threshold"),
    ("synthesize threshold nan", _synth(threshold=float("nan")), "threshold"),
    ("synthesize top zero", _synth(top=0), "top"),
    ("synthesize top str", _synth(top="3"), "top"),
    ("synthesize copies str", _synth(copies="2"), "copies"),
    ("synthesize unknown override", _synth(sample=10), "sample"),
    ("synthesize progress not callable", _synth(progress=3), "progress"),
    # CageComplex
    ("CageComplex scene None", lambda r: CageComplex(None, **SMALL), "scene"),
    ("CageComplex options str", lambda r: CageComplex(CUP, "fast"), "options"),
    ("CageComplex threads None", lambda r: CageComplex(CUP, **SMALL, threads=None), "threads"),
    ("CageComplex eps huge", lambda r: CageComplex(CUP, **SMALL, eps=1e9), "eps"),
    # analyze
    ("analyze pose str", lambda r: analyze(CUP, "abc"), "pose"),
    ("analyze pose short", lambda r: analyze(CUP, [0.0, 0.1]), "pose"),
    ("analyze pose nan", lambda r: analyze(CUP, [0.0, float("nan"), 0.0]), "pose"),
    ("analyze pose None", lambda r: analyze(CUP, None), "pose"),
    ("analyze scene None", lambda r: analyze(None, POSE), "scene"),
    ("analyze time_limit negative", lambda r: analyze(CUP, POSE, time_limit=-1, **SMALL), "time_limit"),
    ("analyze time_limit str", lambda r: analyze(CUP, POSE, time_limit="1", **SMALL), "time_limit"),
    ("analyze upper str", lambda r: analyze(CUP, POSE, upper="yes", **SMALL), "upper"),
    ("analyze resolution negative", lambda r: analyze(CUP, POSE, resolution=-1.0, **SMALL), "resolution"),
    ("analyze cage_complex str", lambda r: analyze(CUP, POSE, cage_complex="x", **SMALL), "cage_complex"),
    # push_sweep
    ("push_sweep scene None", lambda r: pushing.push_sweep(None), "scene"),
    ("push_sweep gravity scene", lambda r: pushing.push_sweep(CUP, **SMALL), "potential"),
    ("push_sweep directions zero", lambda r: pushing.push_sweep(library.scenes.load("v-push"), 0, **SMALL),
     "directions"),
    ("push_sweep directions str", lambda r: pushing.push_sweep(library.scenes.load("v-push"), "5", **SMALL),
     "directions"),
    ("push_sweep angle_limit negative",
     lambda r: pushing.push_sweep(library.scenes.load("v-push"), 3, -0.1, **SMALL), "angle_limit"),
    ("push_sweep angle_limit str",
     lambda r: pushing.push_sweep(library.scenes.load("v-push"), 3, "0.1", **SMALL), "angle_limit"),
    # Scene(...)
    ("Scene polygon None", _scene(polygon=None), "polygon"),
    ("Scene polygon str", _scene(polygon="square"), "polygon"),
    ("Scene polygon two points", _scene(polygon=[[0, 0], [1, 1]]), "polygon"),
    ("Scene polygon 3d", _scene(polygon=[[0, 0, 0], [1, 0, 0], [1, 1, 0]]), "polygon"),
    ("Scene polygon bool", _scene(polygon=[[False, False], [True, False], [True, True]]), "polygon"),
    ("Scene polygon nan", _scene(polygon=[[0, 0], [1, float("nan")], [1, 1]]), "polygon"),
    ("Scene polygon bowtie", _scene(polygon=[[0, 0], [1, 1], [1, 0], [0, 1]]), "polygon"),
    ("Scene gripper None", _scene(gripper=None), "gripper"),
    ("Scene gripper empty", _scene(gripper=()), "gripper"),
    ("Scene gripper number", _scene(gripper=3), "gripper"),
    ("Scene gripper bad polygon", _scene(gripper=([[0, 0], [1, 1]],)), "gripper"),
    ("Scene potential str", _scene(potential="gravity"), "potential"),
    ("Scene potential None", _scene(potential=None), "potential"),
    ("Scene mass zero", _scene(mass=0), "mass"),
    ("Scene mass str", _scene(mass="1"), "mass"),
    ("Scene mass huge gravity", _scene(mass=1e308, potential=Potential("gravity")), "mass"),
    ("Scene name int", _scene(name=3), "name"),
    ("Scene holes polygon", _scene(holes=[[0.2, 0.2], [0.4, 0.2], [0.4, 0.4]]), "holes"),
    ("Scene holes outside", _scene(holes=[[[2, 2], [3, 2], [3, 3]]]), "holes"),
    ("Scene reference short", _scene(reference=[0.5]), "reference"),
    ("Scene original str", _scene(original="x"), "original"),
    ("Scene gripper_holes wrong count", _scene(gripper_holes=((), ())), "gripper_holes"),
    # Scene.from_dict / from_json
    ("from_dict None", lambda r: Scene.from_dict(None), "scene"),
    ("from_dict list", lambda r: Scene.from_dict([1, 2]), "scene"),
    ("from_dict object list", _dict(object=[SQUARE]), "object"),
    ("from_dict unknown key", _dict(froce=5), "froce"),
    ("from_dict potential str", _dict(potential="none"), "potential"),
    ("from_dict gripper list", _dict(gripper=[JAW]), "gripper"),
    ("from_dict polygons dict", _dict(gripper={"polygons": {"a": JAW}}), "gripper.polygons"),
    ("from_dict holes number", _dict(object={"polygon": SQUARE, "holes": 3}), "object.holes"),
    ("from_dict source list", _dict(source=[1]), "source"),
    ("from_json None", lambda r: Scene.from_json(None), "path"),
    ("from_json int", lambda r: Scene.from_json(123), "path"),
    ("from_json missing file", lambda r: Scene.from_json("/proc/version/scene.json"), "scene.json"),
    # Potential
    ("Potential kind int", lambda r: Potential(3), "potential.kind"),
    ("Potential direction None", lambda r: Potential("push", direction=None), "potential.direction"),
    ("Potential g str", lambda r: Potential("gravity", g="9.81"), "potential.g"),
    ("Potential force zero", lambda r: Potential("push", force=0), "potential.force"),
    ("Potential.from_dict None", lambda r: Potential.from_dict(None), "potential"),
    ("Potential.rotated gravity", lambda r: Potential("gravity").rotated(0.1), "push"),
    ("Potential.rotated str", lambda r: Potential("push").rotated("0.1"), "angle"),
    # Result
    ("to_json int", lambda r: r.to_json(123), "path"),
    ("to_json indent str", lambda r: r.to_json(None, indent="1"), "indent"),
    ("to_json under a file", lambda r: r.to_json("/proc/version/out.json"), "out.json"),
    ("from_json result None", lambda r: Result.from_json(None), "path"),
    ("from_json result int", lambda r: Result.from_json(5), "path"),
    ("summary top str", lambda r: r.summary("3"), "top"),
    ("summary top negative", lambda r: r.summary(-1), "top"),
    # Scene methods
    ("penetration_depth (5, 2)", lambda r: CUP.penetration_depth(np.zeros((5, 2))), "poses"),
    ("penetration_depth str", lambda r: CUP.penetration_depth("x"), "poses"),
    ("penetration_depth None", lambda r: CUP.penetration_depth(None), "poses"),
    ("penetration_depth threads str", lambda r: CUP.penetration_depth(np.zeros((1, 3)), threads="2"), "threads"),
    ("collision_free (4,)", lambda r: CUP.collision_free(np.zeros(4)), "poses"),
    ("collision_free threads None", lambda r: CUP.collision_free(np.zeros((1, 3)), threads=None), "threads"),
    ("object_at short", lambda r: CUP.object_at([0, 0]), "pose"),
    ("object_at str", lambda r: CUP.object_at("abc"), "pose"),
    ("holes_at None", lambda r: CUP.holes_at(None), "pose"),
    ("holes_at short", lambda r: CUP.holes_at([0.0]), "pose"),
    # escape_path
    ("escape_path pose str", lambda r: escape.escape_path(CUP, "abc"), "pose"),
    ("escape_path max_nodes zero", lambda r: escape.escape_path(CUP, POSE, max_nodes=0), "max_nodes"),
    ("escape_path time_limit str", lambda r: escape.escape_path(CUP, POSE, time_limit="1"), "time_limit"),
    ("escape_path threads None", lambda r: escape.escape_path(CUP, POSE, threads=None), "threads"),
    ("escape_path scene None", lambda r: escape.escape_path(None, POSE), "scene"),
    # library and importing
    ("library.compose_scene part int", lambda r: library.compose_scene(3, "parallel-jaw", "none"), "part"),
    ("library.compose_scene unknown part", lambda r: library.compose_scene("hexx", "parallel-jaw", "none"),
     "hexx"),
    ("library.compose_scene potential int", lambda r: library.compose_scene("hex", "parallel-jaw", 3),
     "potential"),
    ("library.compose_scene name int", lambda r: library.compose_scene("hex", "parallel-jaw", "none", name=3),
     "name"),
    ("library.scenes.load unknown", lambda r: library.scenes.load("cupp"), "cupp"),
    ("library.scenes.load None", lambda r: library.scenes.load(None), "built-in scene"),
    ("importing.compose_scene object None", lambda r: importing.compose_scene(None, "parallel-jaw"), "object"),
    ("importing.compose_scene gripper int", lambda r: importing.compose_scene("hex", 3), "gripper"),
    ("importing.compose_scene potential list", lambda r: importing.compose_scene("hex", "parallel-jaw", [1]),
     "potential"),
    ("importing.compose_scene max_vertices str",
     lambda r: importing.compose_scene({"polygon": SQUARE}, "parallel-jaw", max_vertices="5"), "max_vertices"),
    ("importing.compose_scene mass str",
     lambda r: importing.compose_scene({"polygon": SQUARE, "mass": "x"}, "parallel-jaw"), "mass"),
    ("importing.load_scene missing", lambda r: importing.load_scene("/proc/version/s.json"), "s.json"),
    # geometry
    ("validate_polygon None", lambda r: geometry.validate_polygon(None, "poly"), "poly"),
    ("validate_polygon str", lambda r: geometry.validate_polygon("abc", "poly"), "poly"),
    ("validate_polygon ragged", lambda r: geometry.validate_polygon([[0, 0], [1], [1, 1]], "poly"), "poly"),
    ("validate_polygon huge int", lambda r: geometry.validate_polygon([[0, 0], [10 ** 400, 0], [1, 1]], "poly"),
     "poly"),
    ("validate_polygon dict", lambda r: geometry.validate_polygon({"a": 1}, "poly"), "poly"),
    ("validate_polygon_with_holes holes int",
     lambda r: geometry.validate_polygon_with_holes(SQUARE, 3, "poly"), "poly"),
    # sim
    ("perturb_trials pose str", lambda r: sim.perturb_trials(CUP, "abc", 0.5, [0.5], 2), "pose"),
    ("perturb_trials trials zero", lambda r: sim.perturb_trials(CUP, POSE, 0.5, [0.5], 0), "trials"),
    ("perturb_trials trials str", lambda r: sim.perturb_trials(CUP, POSE, 0.5, [0.5], "2"), "trials"),
    ("perturb_trials ratios str", lambda r: sim.perturb_trials(CUP, POSE, 0.5, "abc", 2), "ratios"),
    ("perturb_trials ratios negative", lambda r: sim.perturb_trials(CUP, POSE, 0.5, [-1.0], 2), "ratios"),
    ("perturb_trials jobs zero", lambda r: sim.perturb_trials(CUP, POSE, 0.5, [0.5], 2, jobs=0), "jobs"),
    ("perturb_trials energy str", lambda r: sim.perturb_trials(CUP, POSE, "0.5", [0.5], 2), "energy"),
    ("perturb_trials seed str", lambda r: sim.perturb_trials(CUP, POSE, 0.5, [0.5], 2, seed="0"), "seed"),
    ("perturb_trials scene None", lambda r: sim.perturb_trials(None, POSE, 0.5, [0.5], 2), "scene"),
]


def test_the_table_is_large_and_ids_are_unique():
    assert len(CASES) >= 100
    assert len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("call, word", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_misuse_raises_an_ebcage_error_naming_the_argument(result, call, word, tmp_path):
    with pytest.raises(Exception) as e:
        call(result)
    assert isinstance(e.value, EbcageError), f"{type(e.value).__name__}: {e.value}"
    msg = str(e.value)
    assert "\n" not in msg.strip()
    assert word.lower() in msg.lower(), msg

