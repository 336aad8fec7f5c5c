"""Result files read back at full precision (issue 11)."""

import json

import pytest

import ebcage
from ebcage.library import scenes
from ebcage.pushing import push_sweep
from ebcage.results import PushCage, Result


def test_synthesis_result_round_trips(tmp_path):
    res = ebcage.synthesize(scenes.load("cup"), samples=20_000, seed=2)
    res.to_json(tmp_path / "r.json")
    back = Result.from_json(tmp_path / "r.json")
    assert back.to_dict() == res.to_dict()
    assert [c.pose.tolist() for c in back.cages] == [c.pose.tolist() for c in res.cages]


def test_push_result_round_trips(tmp_path):
    res = push_sweep(scenes.load("v-push"), 3, samples=20_000, seed=1)
    res.to_json(tmp_path / "p.json")
    back = Result.from_json(tmp_path / "p.json")
    assert all(isinstance(c, PushCage) for c in back.cages)
    assert [c.to_dict() for c in back.cages] == [c.to_dict() for c in res.cages]


def test_a_scene_given_as_a_result_is_named(tmp_path):
    f = tmp_path / "s.json"
    f.write_text(json.dumps(scenes.load("cup").to_dict()))
    with pytest.raises(ebcage.SceneError, match="scene file, not a result"):
        Result.from_json(f)


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(cages="x"), "'cages' must be a list"),
    (lambda d: d["cages"][0].update(pose=[0, 1]), "pose"),
    (lambda d: d["cages"][0].update(energy="big"), "energy"),
    (lambda d: d["cages"][0].update(energy=-1.0), "non-negative"),
    (lambda d: d.pop("scene"), "not an ebcage result"),
])
def test_bad_result_files_give_one_line_errors(tmp_path, mutate, message):
    d = ebcage.synthesize(scenes.load("cup"), samples=20_000).to_dict()
    mutate(d)
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(d))
    with pytest.raises(ebcage.SceneError, match=message) as e:
        Result.from_json(f)
    assert "\n" not in str(e.value)


def test_symmetry_order_of_parts():
    from ebcage.library import compose_scene
    from ebcage.results import symmetry_order
    assert symmetry_order(compose_scene("star:points=6", "barrett", "none")) == 6
    assert symmetry_order(compose_scene("rect1", "parallel-jaw", "none")) == 4
    assert symmetry_order(compose_scene("tri1", "parallel-jaw", "none")) == 1
    assert symmetry_order(scenes.load("cup")) == 32


def test_symmetric_duplicates_are_merged_keeping_the_higher_bound():
    import math

    import numpy as np

    from ebcage.library import compose_scene
    from ebcage.results import Cage, merge_symmetric
    s = compose_scene("rect2", "parallel-jaw", "none")  # a rectangle: 2-fold symmetric
    c1 = Cage(pose=np.array([0.0, 0.05, 0.3]), energy=0.8, birth=1.0, death=0.0)
    c2 = Cage(pose=np.array([0.0005, 0.05, 0.3 + math.pi + 0.01]), energy=0.1, birth=1.0, death=0.0)
    c3 = Cage(pose=np.array([0.0, 0.05, 0.3 + math.pi / 2]), energy=0.05, birth=1.0, death=0.0)  # not a symmetry
    kept = merge_symmetric([c1, c2, c3], s)
    assert kept == [c1, c3]
