"""What the bounds assume is checked, not trusted (issue 24, item 5): a scene's own polygons lie
inside its ``original`` ones (refused otherwise, on every load), and the slices reach their
outside through the box's corners (a loud failure otherwise, never a cage)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from ebcage.errors import SceneError, SoundnessError
from ebcage.scene import Scene
from ebcage.slices import SliceGraph

SQUARE = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
RING = {"polygon": [[-3, -3], [3, -3], [3, 3], [-3, 3]], "holes": [[[-2, -2], [2, -2], [2, 2], [-2, 2]]]}
# the same chamber with a gap in its top wall: the part leaves through it
OPEN = [[-3, -3], [3, -3], [3, 3], [0.8, 3], [0.8, 2], [2, 2], [2, -2], [-2, -2], [-2, 2], [-0.8, 2],
        [-0.8, 3], [-3, 3]]


def chamber(own_gripper, original_gripper, own_part=SQUARE, original_part=SQUARE) -> dict:
    return {"name": "chamber", "object": {"polygon": own_part}, "gripper": {"polygons": own_gripper},
            "potential": {"kind": "none"},
            "original": {"object": {"polygon": original_part}, "gripper": {"polygons": original_gripper}}}


def test_closed_own_chamber_inside_an_open_original_is_refused():
    """The hand-written scene that got a complete cage: its own chamber is closed, the original open."""
    with pytest.raises(SceneError, match=r"gripper\.polygons\[0\].*not inside original") as e:
        Scene.from_dict(chamber([RING], [OPEN]))
    assert "\n" not in str(e.value)


def test_part_outside_its_original_is_refused_holes_included():
    bigger = [[-0.6, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
    with pytest.raises(SceneError, match="object.polygon"):
        Scene.from_dict(chamber([OPEN], [OPEN], own_part=bigger))
    # the original part has a hole that the own part fills: not inside
    washer = {"polygon": SQUARE, "holes": [[[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]]}
    d = chamber([OPEN], [OPEN])
    d["original"]["object"] = washer
    with pytest.raises(SceneError, match="object.polygon"):
        Scene.from_dict(d)
    # a gripper ring whose own hole is smaller than the original's covers part of that hole
    thin = {"polygon": RING["polygon"], "holes": [[[-2.1, -2.1], [2.1, -2.1], [2.1, 2.1], [-2.1, 2.1]]]}
    with pytest.raises(SceneError, match=r"gripper\.polygons\[0\]"):
        Scene.from_dict(chamber([RING], [thin]))
    with pytest.raises(SceneError, match="polygons"):
        Scene.from_dict(chamber([OPEN, OPEN], [OPEN]))


def test_inner_polygons_are_accepted_touching_included():
    inner_part = [[-0.5, -0.5], [0.5, -0.5], [0.0, 0.5]]            # shares an edge with the square
    thick = {"polygon": RING["polygon"], "holes": [[[-2.5, -2.5], [2.5, -2.5], [2.5, 2.5], [-2.5, 2.5]]]}
    s = Scene.from_dict(chamber([thick], [RING], own_part=inner_part))
    assert s.original is not None and Scene.from_dict(s.to_dict()).to_dict() == s.to_dict()


def test_cli_refuses_the_scene_in_one_line(tmp_path):
    path = tmp_path / "chamber.json"
    path.write_text(json.dumps(chamber([RING], [OPEN])))
    out = tmp_path / "r.json"
    for cmd in (["synth", str(path), "--samples", "2000", "--out", str(out)],
                ["analyze", str(path), "--pose", "0", "0", "0", "--out", str(out)]):
        p = subprocess.run([sys.executable, "-m", "ebcage", *cmd], capture_output=True, text=True, timeout=120)
        assert p.returncode == 2, p.stdout + p.stderr
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and "not inside original" in lines[0] and "Traceback" not in p.stderr
        assert not out.exists()


def test_slices_fail_loudly_when_the_box_corners_are_lost(monkeypatch):
    """If the triangulation moved the box's corners off the box, no vertex would join the
    outside and every pose would look caged: the slices refuse to certify instead."""
    s = Scene.from_dict({"object": {"polygon": SQUARE}, "gripper": {"polygons": [OPEN]},
                         "potential": {"kind": "none"}})
    g = SliceGraph(s, 8, _cache={})
    assert np.isfinite(g.lower_bound(np.array([[0.0, 0.0, 0.0]]))[0])   # the gap lets it out
    real = SliceGraph._triangulated

    def nudged(self, free):
        tc, index = real(self, free)
        return np.nextafter(tc, np.inf), index    # every coordinate one ulp off, corners included
    monkeypatch.setattr(SliceGraph, "_triangulated", nudged)
    with pytest.raises(SoundnessError, match="corners"):
        SliceGraph(s, 8, _cache={})
