"""Issue 25, budgets before work: hostile or huge files are refused before they are parsed or
expanded (sizes, declared counts, non-regular files, referenced files, degenerate geometry),
with one line and exit 2.  The subprocess timeouts are guards only: the tests assert the exit
status and the message."""

import json
import os

import numpy as np
import pytest

from _cli import call as _run  # in this process: the refusals are the point
from _cli import refused as _refused
from _cli import run as _real_run  # the real process, once per file

trimesh = pytest.importorskip("trimesh")


def _synth_part(part, cwd):
    return _run("synth", "--object", part, "--gripper", "parallel-jaw:opening=0.06", "--samples", "20000", "--quiet",
                cwd=cwd)


def _sparse(path, size):
    """A file of ``size`` bytes that takes no disk (a hole)."""
    path.touch()
    os.truncate(path, size)


@pytest.fixture()
def box(tmp_path):
    trimesh.creation.box([0.03, 0.03, 0.02]).export(tmp_path / "box.obj")
    return tmp_path


# ------------------------------------------------------------------ meshes
def test_an_obj_whose_material_file_is_a_fifo_is_read_without_it(box):
    os.mkfifo(box / "m.mtl")
    (box / "fifo.obj").write_text("mtllib m.mtl\nusemtl x\n" + (box / "box.obj").read_text())
    res = _synth_part("fifo.obj", box)
    assert res.returncode == 0, res.stderr  # only the geometry is read: the FIFO is never opened


def test_an_obj_whose_texture_is_a_fifo_is_read_without_it(box):
    os.mkfifo(box / "t.png")
    (box / "m.mtl").write_text("newmtl x\nmap_Kd t.png\n")
    (box / "tex.obj").write_text("mtllib m.mtl\nusemtl x\n" + (box / "box.obj").read_text())
    assert _synth_part("tex.obj", box).returncode == 0


def test_a_gltf_buffer_that_is_a_fifo_is_refused(tmp_path):
    files = trimesh.creation.box([0.03, 0.03, 0.02]).export(file_type="gltf")
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    assert _synth_part("model.gltf", tmp_path).returncode == 0  # the buffers are read when they are files
    buffer = sorted(n for n in files if n.endswith(".bin"))[0]
    (tmp_path / buffer).unlink()
    os.mkfifo(tmp_path / buffer)
    _refused(_synth_part("model.gltf", tmp_path), "not a regular file", buffer)


@pytest.mark.parametrize("make, words", [
    (lambda d: os.mkfifo(d / "p.stl"), ["not a regular file"]),
    (lambda d: os.symlink("/dev/zero", d / "p.stl"), ["not a regular file"]),
    (lambda d: _sparse(d / "p.stl", 500_000_000), ["500 MB"]),
    (lambda d: (d / "p.stl").write_bytes(b"\0" * 80 + (10 ** 9).to_bytes(4, "little") + b"\0" * 100),
     ["truncated or corrupt"]),
])
def test_non_regular_huge_or_lying_mesh_files_are_refused_unread(tmp_path, make, words):
    make(tmp_path)
    _refused(_synth_part("p.stl", tmp_path), *words)


def _binary_stl(path, n):
    tri = np.random.default_rng(0).random((n, 3, 3)).astype("<f4") * 0.03
    rec = np.zeros(n, dtype=[("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["v"] = tri
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + n.to_bytes(4, "little") + rec.tobytes())


XACRO_HAND = ('<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="h">\n'
              '  <xacro:include filename="{}"/>\n</robot>\n')


@pytest.mark.parametrize("make, words", [
    (lambda p: os.mkfifo(p), ["xacro include", "not a regular file"]),   # would block the expansion forever
    (lambda p: os.symlink("/dev/zero", p), ["xacro include", "not a regular file"]),  # would fill the memory
    (lambda p: _sparse(p, 64 * 2**20), ["xacro include", "too large"]),
])
def test_a_xacro_include_that_is_not_a_description_file_is_refused(tmp_path, make, words):
    """Like meshes, every file xacro opens is a regular file of a description's size, checked
    before it is opened; the include given through a folder too (relative to the including file)."""
    pytest.importorskip("yourdfpy")
    pytest.importorskip("xacro")
    (tmp_path / "urdf").mkdir()
    make(tmp_path / "urdf" / "parts.xacro")
    (tmp_path / "urdf" / "hand.xacro").write_text(XACRO_HAND.format("parts.xacro"))
    _refused(_run("synth", "--object", "hex", "--gripper", "urdf/hand.xacro", "--samples", "20000", "--quiet",
                  cwd=tmp_path), "parts.xacro", *words)
    # and a regular include still expands (the check is no stand-in for xacro's own reading)
    (tmp_path / "urdf" / "parts.xacro").unlink()
    (tmp_path / "urdf" / "parts.xacro").write_text(
        '<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <link name="palm"><collision><geometry><box size="0.16 0.02 0.04"/></geometry></collision></link>\n'
        '</robot>\n')
    res = _run("show", "--object", "hex", "--gripper", "urdf/hand.xacro", "--out", "s.png", cwd=tmp_path)
    assert res.returncode == 0 and (tmp_path / "s.png").exists(), res.stderr


def test_a_mesh_over_the_face_budget_is_refused_before_parsing(tmp_path):
    from ebcage.importing.meshes import DEFAULT_MAX_FACES
    _binary_stl(tmp_path / "big.stl", DEFAULT_MAX_FACES + 1)
    _refused(_synth_part("big.stl", tmp_path), f"{DEFAULT_MAX_FACES + 1} faces", "max_faces")
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.02)  # 1280 faces
    for suffix in ("stl", "obj", "ply", "off"):
        sphere.export(tmp_path / f"s.{suffix}")
        _refused(_synth_part(f"s.{suffix}:max_faces=1000", tmp_path), "1280 faces", "max_faces=1000")
    from ebcage.importing import compose_scene
    assert compose_scene(f"{tmp_path}/s.stl:max_faces=2000", "parallel-jaw:opening=0.06").polygon.shape[1] == 2


@pytest.mark.parametrize("vertices, words", [
    (lambda v: v * 1e300, ["coordinates up to"]),
    (lambda v: v * [1, 1, 1e-12], ["no volume"]),  # closed, but flat: no stable pose
])
def test_degenerate_meshes_are_refused_at_once(tmp_path, vertices, words):
    m = trimesh.creation.box([0.03, 0.03, 0.02])
    m.vertices = vertices(np.asarray(m.vertices))
    m.export(tmp_path / "d.obj")
    _refused(_synth_part("d.obj", tmp_path), *words)


# ------------------------------------------------------------------ batch files
# 10 ** 7 strings from seven lines: each list holds the one above ten times
BOMB = "".join("{0}: &{0} [{1}]\n".format(k, ", ".join([("*" + p) if p else "x"] * 10))
               for k, p in zip("abcdefg", ["", "a", "b", "c", "d", "e", "f"])) + "parts: *g\ngrippers: [parallel-jaw]\n"


@pytest.mark.parametrize("text, words", [
    (BOMB, ["anchors and aliases"]),
    ("parts: [tri1]\ngrippers: [parallel-jaw]\nreplicates: 1000000000\n", ["1,000,000,000 jobs", "max_jobs"]),
    ("parts: [tri1]\ngrippers: [parallel-jaw]\ngrid: {" + ", ".join(
        f"{k}: [{', '.join(str(v) for v in range(1, 11))}]" for k in ("samples", "copies", "refine", "slices",
                                                                       "slice_rounds", "top")) + "}\n",
     ["1,000,000 jobs", "max_jobs"]),
    ("a: " + "[" * 50_000 + "]" * 50_000 + "\n", ["nested too deeply"]),
])
def test_batch_files_are_counted_before_they_are_expanded(tmp_path, text, words):
    (tmp_path / "b.yaml").write_text(text)
    _refused(_run("batch", tmp_path / "b.yaml", "--out", tmp_path / "r", "--quiet"), *words)
    assert not (tmp_path / "r").exists()


def test_max_jobs_is_the_stated_limit_and_can_be_raised():
    from ebcage.batch.spec import BatchSpec
    from ebcage.errors import ParameterError
    spec = {"parts": ["tri1", "hex"], "grippers": ["parallel-jaw"], "replicates": 3}
    with pytest.raises(ParameterError, match="6 jobs .* exceed max_jobs=5"):
        BatchSpec.from_dict(dict(spec, max_jobs=5))
    assert len(BatchSpec.from_dict(dict(spec, max_jobs=6)).jobs()) == 6


@pytest.mark.parametrize("make", [lambda p: os.mkfifo(p), lambda p: os.symlink("/dev/zero", p)])
def test_a_batch_file_or_entry_that_is_not_a_regular_file_is_refused(tmp_path, make):
    make(tmp_path / "b.yaml")
    _refused(_run("batch", tmp_path / "b.yaml", "--out", tmp_path / "r", "--quiet"), "not a regular file")
    make(tmp_path / "part.stl")
    make(tmp_path / "s.json")
    for entries in ({"parts": ["part.stl"], "grippers": ["parallel-jaw"]}, {"scenes": ["s.json"]}):
        (tmp_path / "c.json").write_text(json.dumps(entries))
        _refused(_run("batch", tmp_path / "c.json", "--out", tmp_path / "r", "--quiet"), "not a regular file")


def test_a_batch_file_over_the_size_limit_is_refused(tmp_path):
    from ebcage.batch.spec import MAX_BATCH_BYTES
    _sparse(tmp_path / "b.json", MAX_BATCH_BYTES + 1)
    _refused(_real_run("batch", tmp_path / "b.json", "--out", tmp_path / "r", "--quiet"), "MB")


# ------------------------------------------------------------------ simulation trials
def test_simulation_trials_are_capped_like_samples(tmp_path):
    pytest.importorskip("pymunk")
    from ebcage.errors import ParameterError
    from ebcage.library import scenes
    from ebcage.sim import perturb_trials
    from ebcage.sim.pool import MAX_TRIALS
    with pytest.raises(ParameterError, match="trials"):
        perturb_trials(scenes.load("cup"), [0, 0.0499, 0], 0.5886, [0.5], trials=MAX_TRIALS + 1)
    with pytest.raises(ParameterError, match="ratios"):
        perturb_trials(scenes.load("cup"), [0, 0.0499, 0], 0.5886, [0.5, 1, 2], trials=MAX_TRIALS // 2)
    import ebcage
    ebcage.synthesize(scenes.load("cup"), samples=20_000, seed=0).to_json(tmp_path / "r.json")
    _refused(_run("simulate", tmp_path / "r.json", "--trials", "1000000000", "--quiet"), "trials")
