"""The published JSON Schemas of scene and result files (src/ebcage/data/schemas) accept what
ebcage writes (built-in scenes, ``ebcage import``, ``--save-scene``, synth, push and analyze
results) and refuse the bad scenes that Scene.from_dict refuses (issue 11)."""

from __future__ import annotations

import json
from importlib import resources

import jsonschema
import pytest
from referencing import Registry, Resource

import ebcage
from ebcage.analysis import analyze
from ebcage.cli import main
from ebcage.library import scenes
from ebcage.pushing import push_sweep
from test_scene_strict import BAD


def _schema(name: str) -> dict:
    return json.loads(resources.files("ebcage").joinpath("data", "schemas", name).read_text())


SCENE, RESULT = _schema("scene.schema.json"), _schema("result.schema.json")
REGISTRY = Registry().with_resources([(s["$id"], Resource.from_contents(s)) for s in (SCENE, RESULT)])


def validator(schema: dict) -> jsonschema.Draft202012Validator:
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema, registry=REGISTRY, format_checker=None)


def errors(schema: dict, doc) -> list:
    return [e.message for e in validator(schema).iter_errors(doc)]


@pytest.mark.parametrize("name", scenes.names())
def test_every_built_in_scene_validates(name):
    text = resources.files("ebcage").joinpath("data", "scenes", f"{name}.json").read_text()
    assert errors(SCENE, json.loads(text)) == []
    assert errors(SCENE, scenes.load(name).to_dict()) == []


def test_scenes_written_by_import_and_save_scene_validate(tmp_path, capsys):
    imported, saved = tmp_path / "imported.json", tmp_path / "saved.json"
    washer = tmp_path / "washer.json"
    washer.write_text(json.dumps({"object": {"polygon": [[-2, -2], [2, -2], [2, 2], [-2, 2]],
                                             "holes": [[[-1, -1], [1, -1], [1, 1], [-1, 1]]]},
                                  "gripper": {"polygons": [[[-3, -3], [3, -3], [3, -2.5], [-3, -2.5]]]},
                                  "potential": {"kind": "push", "direction": [0, 1], "friction": 0.3}}))
    assert main(["import", "--object", "L:size=0.08", "--gripper", "parallel-jaw",
                 "--potential", "push:direction=1,1,friction=0.3,gripper_mass=0.2", "--out", str(imported)]) == 0
    assert main(["synth", str(washer), "--samples", "3000", "--quiet", "--save-scene", str(saved)]) == 0
    for path in (imported, saved):
        doc = json.loads(path.read_text())
        assert errors(SCENE, doc) == [], path.name
        assert ebcage.Scene.from_json(path).to_dict() == doc


def test_results_of_synth_push_and_analyze_validate(tmp_path):
    synth = ebcage.synthesize(scenes.load("cup"), samples=5000, seed=0)
    push = push_sweep(scenes.load("v-push"), 3, samples=5000, seed=0)
    an = analyze(scenes.load("cup"), (0.0, 0.0498, 0.0), samples=5000, time_limit=2.0)
    for doc in (synth.to_dict(), push.to_dict(), an.to_dict()):
        assert errors(RESULT, json.loads(json.dumps(doc))) == []
    path = tmp_path / "r.json"
    synth.to_json(path)
    assert errors(RESULT, json.loads(path.read_text())) == []
    # a scene is not a result, nor the reverse
    assert errors(RESULT, synth.scene.to_dict()) and errors(SCENE, synth.to_dict())
    bad = synth.to_dict()
    bad["cages"] = [{**(bad["cages"] or [{"pose": [0, 0, 0], "energy": 1.0, "complete": False, "birth": 1.0,
                                          "death": 0.0, "persistence": 1.0}])[0], "enrgy": 1.0}]
    assert errors(RESULT, bad)


# the bad cases of test_scene_strict that a schema can express (not NaN, overflow or geometry)
SCHEMA_BAD = {"misspelt force", "misspelt kind key", "unknown top-level key", "misspelt name", "misspelt mass",
              "misspelt holes", "misspelt polygons", "gripper polygon dict key", "gravity with force",
              "misspelt g", "none with direction", "misspelt friction", "original key", "missing potential",
              "unknown kind", "zero direction", "negative force", "boolean coordinate", "boolean mass",
              "string name"}


def test_the_schema_refuses_the_bad_scenes():
    table = {what: d for what, d, _ in BAD}
    assert SCHEMA_BAD <= set(table)
    for what in sorted(SCHEMA_BAD):
        assert errors(SCENE, table[what]), what
