"""A fixed-seed fuzz of the command line: random options and values on the commands never
give a traceback; every failure is one line with exit status 2 (issue 11)."""

import numpy as np
import pytest

from ebcage.cli import main

VALUES = ["0", "-1", "1e-300", "1e9", "nan", "inf", "abc", "", "99999999999", "-1e-05", "0.5", "3", "1,2",
          "0:1:3", "x=1", "push:direction=0,0", "gravity:g=-1", "L:size=-1", "parallel-jaw:opening=abc",
          "hex", "four-disc:ring_radius=0.085", "/dev/null", "missing.json", "cup"]
OPTIONS = ["--samples", "--seed", "--copies", "--lambda", "--eps", "--nu", "--threads", "--max-memory",
           "--threshold", "--top", "--filtration", "--object", "--gripper", "--potential", "--directions",
           "--angle-limit", "--time-limit", "--dpi", "--size", "--param", "--seeds"]


def _argv(rng):
    command = rng.choice(["synth", "push", "analyze", "sweep"])
    argv = [command, str(rng.choice(["cup", "v-push", "nowhere", "ring"]))]
    if command == "analyze":
        argv += ["--pose", *[str(rng.choice(VALUES)) for _ in range(3)], "--no-upper"]
    for _ in range(int(rng.integers(1, 4))):
        argv += [str(rng.choice(OPTIONS)), str(rng.choice(VALUES))]
    return argv + ["--samples", "2000", "--quiet"]


@pytest.mark.parametrize("case", range(40))
def test_random_arguments_never_give_a_traceback(case, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = _argv(np.random.default_rng(1000 + case))
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own refusal
        code = e.code
    err = capsys.readouterr().err
    assert code in (0, 2), (argv, code, err)
    assert "Traceback" not in err
    if code == 2:
        assert err.strip().count("\n") == 0 and err.startswith("ebcage: error:"), (argv, err)
