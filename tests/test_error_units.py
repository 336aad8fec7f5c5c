"""Library errors speak the API's names and units; the command line says its own flags.

``max_memory`` is in bytes in the API and ``--max-memory`` in GB on the command line; a result
without its scene asks Python callers for ``scene=`` and the command line for ``--scene``.
"""

import json

import pytest

from ebcage.cli import in_flags, main
from ebcage.errors import ParameterError, SceneError
from ebcage.options import RAISE_LIMIT, MemoryEstimate, check_memory

pytest.importorskip("jinja2")
from ebcage.report import report_file  # noqa: E402
from ebcage.report.reading import GIVE_SCENE  # noqa: E402


def test_memory_refusal_names_the_api_limit_in_bytes_and_the_cli_says_gb():
    with pytest.raises(ParameterError) as e:
        check_memory(MemoryEstimate(base=1.5e8, polygons=0, samples=1e9, sample_count=10), 5e8, "sampling")
    text = str(e.value)
    assert RAISE_LIMIT in text and "max_memory" in text and "bytes" in text and "--max-memory" not in text
    said = in_flags(text)
    assert "raise --max-memory (GB)" in said and "max_memory" not in said and "bytes" not in said
    assert said.replace("raise --max-memory (GB)", RAISE_LIMIT) == text  # nothing else is changed


def test_a_result_without_its_scene_asks_for_scene_in_python_and_for_the_flag_on_the_command_line(
        tmp_path, capsys):
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"cages": []}))
    with pytest.raises(SceneError, match="scene=SCENE") as e:
        report_file(old, tmp_path / "a.html", rerun=False)
    assert GIVE_SCENE in str(e.value) and "--scene" not in str(e.value)
    assert main(["report", str(old), "--out", str(tmp_path / "b.html"), "--no-rerun"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ebcage: error:") and "--scene SCENE" in err and "scene=SCENE" not in err, err
    assert not (tmp_path / "a.html").exists() and not (tmp_path / "b.html").exists()


def test_messages_of_modules_not_loaded_pass_unchanged():
    assert in_flags("samples must be positive, got 0") == "samples must be positive, got 0"


def _cli_error(capsys, *argv):
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ebcage: error:") and err.count("\n") == 0, err
    return err


def test_every_phrase_the_cli_translates_is_where_the_table_says():
    """A phrase moved or renamed would silently stop being translated: each entry must resolve."""
    import importlib

    from ebcage.cli import _API_PHRASES
    for module, name, flag in _API_PHRASES:
        try:
            phrase = getattr(importlib.import_module(module), name)
        except ImportError as e:  # an optional extra (e.g. the studio's) that is not installed
            pytest.skip(f"{module}: {e}")
        assert isinstance(phrase, str) and phrase and phrase not in flag and "--" not in phrase, (module, name)
        assert "--" in flag, (module, name, flag)
        assert in_flags(phrase) == flag, (module, name, in_flags(phrase))  # no other phrase spoils it


def test_scheduler_refusal_names_the_parameter_and_the_cli_the_flag(tmp_path, capsys):
    from ebcage.batch.run import check_scheduler_address
    with pytest.raises(ParameterError) as e:
        check_scheduler_address("http://example.org")
    assert str(e.value).startswith("scheduler='http://example.org': not a Dask") and "--" not in str(e.value)
    pytest.importorskip("distributed")
    spec = tmp_path / "b.json"
    spec.write_text(json.dumps({"parts": ["tri1"], "grippers": ["parallel-jaw"]}))
    err = _cli_error(capsys, "batch", spec, "--out", tmp_path / "r", "--scheduler", "garbage", "--quiet")
    assert "--scheduler 'garbage': not a Dask scheduler address" in err and "scheduler=" not in err, err
    assert not (tmp_path / "r").exists() or not any((tmp_path / "r").glob("*.parquet"))


def test_results_folder_refusal_names_out_and_the_cli_the_flag(tmp_path, capsys):
    pytest.importorskip("pyarrow")
    from ebcage.batch import run
    from ebcage.batch.store import Store
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "mine.txt").write_text("keep")
    with pytest.raises(ParameterError) as e:
        Store(taken)
    assert str(e.value).startswith(f"the results folder out={str(taken)!r} is not empty") and "--" not in str(e.value)
    spec = {"parts": ["tri1"], "grippers": ["parallel-jaw"]}
    with pytest.raises(ParameterError, match="give out=FOLDER") as e:
        run(spec)
    assert "--out" not in str(e.value)
    (tmp_path / "b.json").write_text(json.dumps(spec))
    err = _cli_error(capsys, "batch", tmp_path / "b.json", "--out", taken, "--quiet")
    assert f"the results folder --out {str(taken)!r} is not empty" in err and "out=" not in err, err
    assert (taken / "mine.txt").read_text() == "keep" and sorted(p.name for p in taken.iterdir()) == ["mine.txt"]


def test_bad_energy_ratios_name_the_api_and_the_cli_the_flag(tmp_path, capsys):
    from ebcage.sim import parse_ratios
    with pytest.raises(ParameterError) as e:
        parse_ratios("1:2")
    assert str(e.value).startswith("bad energy ratios '1:2'") and "--" not in str(e.value)
    pytest.importorskip("pymunk")
    from ebcage import synthesize
    from ebcage.library import scenes
    res = tmp_path / "cup.json"
    synthesize(scenes.load("cup"), samples=3000, seed=1).to_json(res)
    err = _cli_error(capsys, "simulate", res, "--trials", "1", "--energy-ratio", "1:2")
    assert "bad --energy-ratio '1:2'" in err and "energy ratios" not in err, err


def test_memory_refusal_for_big_polygons_names_max_vertices_and_the_cli_the_import_flag():
    from ebcage.options import SIMPLIFY_FILES
    with pytest.raises(ParameterError) as e:
        check_memory(MemoryEstimate(base=1e7, polygons=3e8, samples=1e6, part_vertices=99_988,
                                    gripper_vertices=12), 2e8, "sampling")
    text = str(e.value)
    assert SIMPLIFY_FILES in text and "max_vertices=N" in text and "--" not in text
    said = in_flags(text)
    assert "ebcage import --max-vertices N for mesh" in said and "raise --max-memory (GB)" in said
    assert "max_vertices=N" not in said


def test_push_refusals_name_the_api_and_the_cli_the_flags(capsys):
    from ebcage.library import scenes
    from ebcage.pushing import push_sweep
    with pytest.raises(ParameterError) as e:
        push_sweep(scenes.load("cup"), directions=1, samples=100)
    assert "potential='push:direction=0,1'" in str(e.value) and "--" not in str(e.value)
    err = _cli_error(capsys, "push", "cup", "--samples", "100", "--quiet")
    assert "--potential push:direction=0,1" in err and "potential=" not in err, err
    pytest.importorskip("pymunk")
    from ebcage.sim.model import push_direction
    with pytest.raises(ParameterError) as e:
        push_direction(scenes.load("cup"))
    assert "direction=(VX, VY)" in str(e.value) and "--" not in str(e.value)
    assert "(--direction VX,VY)" in in_flags(str(e.value))


def test_missing_ros_package_names_the_option_and_variable_and_the_cli_the_flag(tmp_path, monkeypatch):
    from ebcage.importing.ros import PACKAGE_PATH_ENV, PackageFinder
    monkeypatch.delenv(PACKAGE_PATH_ENV, raising=False)
    for var in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"):
        monkeypatch.delenv(var, raising=False)
    with pytest.raises(SceneError) as e:
        PackageFinder(tmp_path / "hand.urdf", "hand.urdf").find("no_such_pkg")
    text = str(e.value)
    assert f"{PACKAGE_PATH_ENV} (unset)" in text and f"set {PACKAGE_PATH_ENV}=DIR" in text and "--" not in text
    said = in_flags(text)
    assert "--package-path (unset)" in said and said.endswith("give package_path=DIR or --package-path DIR")
    assert PACKAGE_PATH_ENV not in said


def test_studio_port_refusal_names_port_and_the_cli_the_flag(capsys):
    pytest.importorskip("starlette")
    import socket

    from ebcage.studio.server import free_socket
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen(1)
    port = taken.getsockname()[1]
    try:
        with pytest.raises(ParameterError) as e:
            free_socket(port)
        assert str(e.value).startswith(f"port={port}: cannot listen on 127.0.0.1") and "--" not in str(e.value)
        err = _cli_error(capsys, "studio", "cup", "--port", port, "--no-browser")
        assert f"--port {port}: cannot listen" in err and "port=" not in err, err
    finally:
        taken.close()


def test_sweep_parameter_refusal_names_the_argument_and_the_cli_the_flag(capsys):
    from ebcage.library import parse_sweep_param
    with pytest.raises(ParameterError, match=r"^param must be") as e:
        parse_sweep_param("opening")
    assert "--" not in str(e.value)
    err = _cli_error(capsys, "sweep", "--param", "opening", "--object", "hex", "--gripper", "parallel-jaw")
    assert "--param must be" in err, err


def test_no_library_error_names_a_command_line_flag():
    """Outside ``ebcage.cli`` (and the example scripts' own command lines) a raised message speaks
    the API; a flag may appear only inside a quoted command (``'ebcage synth SCENE --out
    RESULT.json'`` says how a file is made)."""
    import ast
    import re
    from pathlib import Path

    import ebcage
    flag = re.compile(r"(?<![\w-])--[a-z][a-z-]*")
    quoted_command = re.compile(r"'ebcage [^']*'")
    root = Path(ebcage.__file__).parent
    found = []
    for path in sorted(root.rglob("*.py")):
        if {"cli", "examples"} & set(path.relative_to(root).parts):  # the command lines (the examples are scripts)
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                for c in ast.walk(node.exc):
                    if isinstance(c, ast.Constant) and isinstance(c.value, str) and \
                            flag.search(quoted_command.sub("", c.value)):
                        found.append(f"{path.relative_to(root)}:{node.lineno}: {c.value!r}")
    assert not found, "\n".join(found)
