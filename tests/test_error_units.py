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
