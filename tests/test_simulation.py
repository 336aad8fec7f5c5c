"""Physics validation with pymunk (issue 5): certified bounds hold in simulation, escapes above
the true escape energy happen, trials replay exactly, results do not depend on the job count."""
import json
import math

import numpy as np
import pytest

pytest.importorskip("pymunk")

import ebcage  # noqa: E402
from ebcage import sim  # noqa: E402
from ebcage._workers import Terminated  # noqa: E402
from ebcage.errors import EbcageError, ParameterError, SceneError  # noqa: E402
from ebcage.library import scenes  # noqa: E402

CUP_U_STAR = 1.0 * 9.81 * 0.06                       # m g H, from rest
REST = (0.0, 0.05 * math.cos(math.pi / 32), 0.0)    # the 32-gon flat on the cup's floor


@pytest.fixture(scope="module")
def cup_result(cup):
    return ebcage.synthesize(cup, samples=50_000, seed=0, threads=1)


@pytest.fixture(scope="module")
def vpush_result():
    return ebcage.synthesize(scenes.load("v-push"), samples=50_000, seed=0, threads=1)


@pytest.mark.slow
def test_half_the_certified_energy_never_escapes(cup, cup_result):
    best = cup_result.best
    assert best is not None and not best.complete and 0 < best.energy <= CUP_U_STAR
    (row,) = sim.perturb_trials(cup, best.pose, best.energy, [0.5], trials=200, seed=0)
    assert row["trials"] == 200 and row["kinetic"] == pytest.approx(0.5 * best.energy)
    assert row["successes"] == 200, f"escapes below the certified bound: {row['escaped_trials']}"
    assert row["contradictions"] == []
    # energy is conserved to well under the 50 % margin (measured: about 0.5 % of the kick)
    assert row["max_drift"] < 0.02
    assert row["ci_low"] > 0.98 and row["ci_high"] == 1.0


def test_three_times_the_true_escape_energy_mostly_escapes(cup):
    (row,) = sim.perturb_trials(cup, REST, CUP_U_STAR, [3.0], trials=30, seed=0)
    assert row["rate"] < 0.5, row
    assert row["max_drift"] < 0.02
    assert row["mean_escape_time"] is not None and row["mean_escape_time"] < 10.0


def test_kick_has_exactly_the_requested_kinetic_energy(cup):
    m = sim.scene_model(cup)
    for trial in range(5):
        tr = sim.replay_trial(cup, REST, trial, seed=4, energy=0.3, ratio=0.7, duration=0.01)
        vx, vy, w = tr.info["velocity"]
        ke = 0.5 * m.mass * (vx * vx + vy * vy) + 0.5 * m.moment * w * w
        assert ke == pytest.approx(0.21, rel=1e-12)
    # the moment is the polygon's polar moment about its centroid (disk: close to m r^2 / 2)
    assert m.moment == pytest.approx(0.5 * 0.05 ** 2, rel=0.02)


def test_part_outside_the_gripper_escapes_trivially(cup):
    # far away: outside the grown bounding box from the start
    (row,) = sim.perturb_trials(cup, (0.5, 0.05, 0.0), 0.1, [0.5], trials=3, seed=0)
    assert row["successes"] == 0 and row["mean_escape_time"] == 0.0
    # beside the cup, inside the box: it falls out under gravity within a fraction of a second
    (row,) = sim.perturb_trials(cup, (0.16, 0.03, 0.0), 0.1, [0.01], trials=3, seed=0, warn=False)
    assert row["successes"] == 0 and 0 < row["mean_escape_time"] < 0.5


def test_escape_below_the_bound_is_reported_loudly(cup, caplog):
    # a deliberately wrong "certified" energy (10x the truth): escapes at ratio 0.5 contradict it
    # (reported as a warning of the "ebcage.sim" logger: Python prints it on stderr by default)
    with caplog.at_level("WARNING", logger="ebcage.sim"):
        rows = sim.perturb_trials(cup, REST, 10 * CUP_U_STAR, [0.5], trials=4, seed=0, duration=1.0)
    assert rows[0]["contradictions"] == rows[0]["escaped_trials"] != []
    err = caplog.text
    assert "CERTIFIED BOUND CONTRADICTED" in err and "seed 0" in err
    assert f"trial index(es) {rows[0]['contradictions']}" in err


def test_replay_is_bitwise_identical_and_matches_the_batch(cup):
    rows = sim.perturb_trials(cup, REST, CUP_U_STAR, [2.0], trials=6, seed=7, duration=0.3)
    esc = set(rows[0]["escaped_trials"])
    assert 0 < len(esc) < 6
    for trial in (min(esc), min(set(range(6)) - esc)):
        a = sim.replay_trial(cup, REST, trial, seed=7, energy=CUP_U_STAR, ratio=2.0, duration=0.3)
        b = sim.replay_trial(cup, REST, trial, seed=7, energy=CUP_U_STAR, ratio=2.0, duration=0.3)
        for k in ("t", "poses", "gripper", "energy"):
            assert np.array_equal(getattr(a, k), getattr(b, k)), k
        assert a.success == (trial not in esc)
        if not a.success:  # the replay escapes at the batch's escape time
            assert a.time == pytest.approx(a.t[-1])
        assert len(a.t) > 10 and a.poses.shape == (len(a.t), 3)
    # a different seed is a different trial
    c = sim.replay_trial(cup, REST, 0, seed=8, energy=CUP_U_STAR, ratio=2.0, duration=0.05)
    d = sim.replay_trial(cup, REST, 0, seed=7, energy=CUP_U_STAR, ratio=2.0, duration=0.05)
    assert not np.array_equal(c.poses, d.poses)


def test_jobs_do_not_change_the_rows(cup, vpush_result):
    kw = dict(trials=6, seed=3, duration=0.5)
    a = sim.perturb_trials(cup, REST, CUP_U_STAR, [0.5, 2.5], jobs=1, **kw)
    b = sim.perturb_trials(cup, REST, CUP_U_STAR, [0.5, 2.5], jobs=2, **kw)
    assert a == b
    assert json.loads(json.dumps(a)) == a  # JSON-serialisable as they are
    s = vpush_result.scene
    p1 = sim.push_trials(s, vpush_result.best.pose, (0, 1), 4, seed=1, jobs=1, baseline=True)
    p2 = sim.push_trials(s, vpush_result.best.pose, (0, 1), 4, seed=1, jobs=2, baseline=True)
    assert p1 == p2


def test_complete_cage_uses_absolute_energies():
    s = scenes.load("ring-spin")
    (row,) = sim.perturb_trials(s, (0.0, 0.0, 0.0), None, [0.05], trials=3, seed=0, duration=0.5)
    assert row["absolute"] and row["kinetic"] == 0.05 and row["energy"] is None
    assert row["successes"] == 3 and row["contradictions"] == []


def test_push_keeps_the_part_from_the_cage_pose_more_than_from_random(vpush_result):
    s, best = vpush_result.scene, vpush_result.best
    cage = sim.push_trials(s, best.pose, s.potential.direction, trials=40, seed=0, cage=0)
    base = sim.push_trials(s, None, s.potential.direction, trials=40, seed=0, baseline=True)
    assert cage["mode"] == "push" and base["mode"] == "push-baseline"
    assert cage["rate"] >= 0.9, cage
    assert base["rate"] < cage["rate"] - 0.2, base
    tr = sim.replay_trial(s, best.pose, 0, seed=0, mode="push", record_every=50)
    assert tr.success == (0 not in cage["failed_trials"])
    # the gripper travelled the push distance along +y, and took the part with it
    travel = tr.gripper[-1, :2] - tr.gripper[0, :2]
    assert np.hypot(*travel) == pytest.approx(0.15, rel=1e-6) and travel[1] > 0.14
    if tr.success:
        assert tr.poses[-1, 1] - tr.poses[0, 1] > 0.1


def test_bad_arguments(cup):
    with pytest.raises(ParameterError):
        sim.perturb_trials(cup, REST, 0.5, [0.0], trials=2)
    with pytest.raises(ParameterError):
        sim.perturb_trials(cup, REST, 0.5, [0.5], trials=0)
    with pytest.raises(ParameterError):
        sim.perturb_trials(cup, (0.0, 0.0, 0.0), 0.5, [0.5], trials=2)  # in the floor
    with pytest.raises(ParameterError):
        sim.perturb_trials(cup, REST, 0.5, [0.5], trials=2, dtt=1e-3)
    with pytest.raises(ParameterError):
        sim.push_trials(cup, REST, (0, 0), trials=2)
    assert sim.parse_ratios("0.25:3:6") == [0.25, 0.8, 1.35, 1.9, 2.45, 3.0]
    for bad in ("1:2", "0:1:3", "a:b:c", "1:2:0", "", "-1", "nan"):
        with pytest.raises(ParameterError):
            sim.parse_ratios(bad)


def test_wilson_interval():
    lo, hi = sim.wilson_interval(41, 100)
    assert lo == pytest.approx(0.3187, abs=1e-4) and hi == pytest.approx(0.5080, abs=1e-4)
    assert sim.wilson_interval(0, 10)[0] == 0.0 and sim.wilson_interval(10, 10)[1] == 1.0


# ------------------------------------------------------------------------- CLI
def _parser():
    from ebcage.cli import build_parser
    return build_parser()


def _cli(*argv):
    args = _parser().parse_args(list(argv))
    return args.func(args)


def test_cli_perturb_writes_json_plot_and_video(tmp_path, cup_result, capsys):
    res = tmp_path / "cup.json"
    cup_result.to_json(res)
    out, fig, gif = tmp_path / "rows.json", tmp_path / "ret.png", tmp_path / "trial.gif"
    code = _cli("simulate", str(res), "--mode", "perturb", "--trials", "3", "--energy-ratio", "0.5:2.5:2",
                "--out", str(out), "--plot", str(fig), "--video", str(gif), "--quiet")
    assert code == 0
    d = json.loads(out.read_text())
    assert d["mode"] == "perturb" and len(d["rows"]) == 2
    assert [r["ratio"] for r in d["rows"]] == [0.5, 2.5] and d["rows"][0]["successes"] == 3
    assert {"cage", "trials", "successes", "rate", "ci_low", "ci_high"} <= set(d["rows"][0])
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    text = capsys.readouterr().out
    assert "perturb" in text and "95% CI" in text


def test_cli_push_with_baseline(tmp_path, vpush_result, capsys):
    res = tmp_path / "v.json"
    vpush_result.to_json(res)
    out = tmp_path / "push.json"
    assert _cli("simulate", str(res), "--mode", "push", "--trials", "4", "--baseline", "--out", str(out),
                "--quiet") == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["mode"] for r in rows] == ["push", "push-baseline"]


def test_cli_bad_input(tmp_path, cup_result):
    with pytest.raises(SceneError, match="cannot read"):
        _cli("simulate", str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(SceneError, match="invalid JSON"):
        _cli("simulate", str(bad))
    bad.write_text(json.dumps({"cages": []}))
    with pytest.raises(SceneError, match="not an ebcage result"):
        _cli("simulate", str(bad))
    d = json.loads(cup_result.to_json())
    d["cages"][0]["pose"] = [0, 1]
    bad.write_text(json.dumps(d))
    with pytest.raises(SceneError, match="pose"):
        _cli("simulate", str(bad))
    d["cages"] = []
    bad.write_text(json.dumps(d))
    with pytest.raises(ParameterError, match="no cages"):
        _cli("simulate", str(bad))
    good = tmp_path / "good.json"
    cup_result.to_json(good)
    with pytest.raises(ParameterError, match="energy ratios"):  # the library says the API, not the flag
        _cli("simulate", str(good), "--energy-ratio", "1:2")
    with pytest.raises(ParameterError, match="direction"):
        _cli("simulate", str(good), "--mode", "push")  # gravity scene: no push direction
    # every message is one line, and they are all EbcageErrors (the CLI exits 2 on them)
    try:
        _cli("simulate", str(good), "--energy-ratio", "0:1:3")
    except EbcageError as e:
        assert "\n" not in str(e)


# ------------------------------------------------- hardening (issue 11): outputs, signals
def test_library_reports_progress_through_the_callback_and_prints_nothing(cup, capsys):
    for jobs in (1, 2):
        calls = []
        (row,) = sim.perturb_trials(cup, REST, CUP_U_STAR, [0.5], trials=5, seed=0, jobs=jobs, duration=0.05,
                                    progress=lambda done, total: calls.append((done, total)))
        assert row["trials"] == 5
        assert calls[0] == (0, 5) and calls[-1] == (5, 5)
        assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert capsys.readouterr() == ("", "")
    with pytest.raises(ParameterError, match="progress"):
        sim.perturb_trials(cup, REST, CUP_U_STAR, [0.5], trials=1, duration=0.01, progress=True)


def test_fast_stepping_adapter_matches_the_public_api(cup, vpush_result, monkeypatch):
    # the one adapter to pymunk's internals is only a shortcut: pymunk's public Space.step
    # gives the same trajectories bit for bit
    from ebcage.sim import perturb, push
    s, pose = vpush_result.scene, vpush_result.best.pose
    fast = [sim.replay_trial(cup, REST, 1, seed=2, energy=CUP_U_STAR, ratio=2.0, duration=0.2, record_every=10),
            sim.replay_trial(s, pose, 1, seed=2, mode="push", distance=0.03, record_every=10)]
    monkeypatch.setattr(perturb, "stepper", lambda space: space.step)
    monkeypatch.setattr(push, "stepper", lambda space: space.step)
    public = [sim.replay_trial(cup, REST, 1, seed=2, energy=CUP_U_STAR, ratio=2.0, duration=0.2, record_every=10),
              sim.replay_trial(s, pose, 1, seed=2, mode="push", distance=0.03, record_every=10)]
    for a, b in zip(fast, public):
        assert len(a.t) > 5
        for k in ("t", "poses", "gripper", "energy"):
            assert np.array_equal(getattr(a, k), getattr(b, k)), k


def _no_trials(monkeypatch):
    """Make any trial run fail the test: the checks must come first."""
    from ebcage.cli import simulate

    def refuse(*args, **kwargs):
        raise AssertionError("trials ran before the output paths were checked")
    for name in ("perturb_trials", "push_trials"):
        monkeypatch.setattr(simulate, name, refuse)


@pytest.mark.parametrize("case, words", [
    ("plot_txt", ["--plot", "'.txt'"]),
    ("plot_no_ext", ["--plot", "format"]),
    ("video_avi", ["--video", "'.avi'", ".gif", ".mp4"]),
    ("video_png", ["--video", "'.png'"]),
    ("out_dir", ["--out", "directory"]),
    ("out_device", ["--out", "not a regular file"]),
    ("out_input", ["--out", "input"]),
    ("out_under_file", ["--out", "not a directory"]),
    ("out_same_as_plot", ["--plot", "--out", "same file"]),
])
def test_cli_checks_every_output_path_before_the_trials(tmp_path, cup_result, capsys, monkeypatch, case, words):
    from ebcage.cli import main
    res = tmp_path / "cup.json"
    cup_result.to_json(res)
    before = res.read_bytes()
    (tmp_path / "folder").mkdir()
    (tmp_path / "plain").write_text("x")
    flags = {"plot_txt": ["--plot", str(tmp_path / "fig.txt")],
             "plot_no_ext": ["--plot", str(tmp_path / "fig")],
             "video_avi": ["--video", str(tmp_path / "trial.avi")],
             "video_png": ["--video", str(tmp_path / "trial.png")],
             "out_dir": ["--out", str(tmp_path / "folder")],
             "out_device": ["--out", "/dev/null"],
             "out_input": ["--out", str(res)],
             "out_under_file": ["--out", str(tmp_path / "plain" / "rows.json")],
             "out_same_as_plot": ["--out", str(tmp_path / "a.png"), "--plot", str(tmp_path / "a.png")]}[case]
    listing = sorted(p.name for p in tmp_path.iterdir())
    _no_trials(monkeypatch)
    assert main(["simulate", str(res), "--trials", "2", "--quiet", *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ebcage: error: ") and err.count("\n") == 1, err
    assert all(w in err for w in words), err
    assert sorted(p.name for p in tmp_path.iterdir()) == listing  # nothing written
    assert res.read_bytes() == before


def test_cli_writes_mp4_and_follows_a_symlinked_output(tmp_path, cup_result, capsys):
    res = tmp_path / "cup.json"
    cup_result.to_json(res)
    target, link, video = tmp_path / "rows.json", tmp_path / "link.json", tmp_path / "trial.mp4"
    target.write_text("old")
    link.symlink_to(target)
    assert _cli("simulate", str(res), "--trials", "1", "--energy-ratio", "3", "--out", str(link),
                "--video", str(video), "--quiet") == 0
    assert link.is_symlink() and json.loads(target.read_text())["mode"] == "perturb"
    data = video.read_bytes()
    assert data[4:8] == b"ftyp"                       # an ISO media (MP4) file, not GIF bytes
    assert not data.startswith(b"GIF")


def test_videos_carry_a_scale_bar_and_the_force_arrow(cup, vpush_result, tmp_path):
    from matplotlib.offsetbox import AnchoredOffsetbox
    from matplotlib.text import Annotation

    from ebcage.plotting.simulation import save_video, trial_figure
    tr = sim.replay_trial(cup, REST, 0, seed=0, energy=CUP_U_STAR, ratio=0.5, duration=0.2, record_every=100)
    save_video(cup, tr, tmp_path / "t.gif", fps=10)
    assert (tmp_path / "t.gif").read_bytes()[:6] == b"GIF89a"
    ax = trial_figure(cup, tr).axes[0]
    bars = [a for a in ax.get_children() if isinstance(a, AnchoredOffsetbox)]
    (arrow,) = [a for a in ax.get_children() if isinstance(a, Annotation)]
    assert len(bars) == 1 and "gravity" in [t.get_text() for t in ax.texts]
    assert arrow.xy[1] < arrow.xyann[1] and arrow.xy[0] == pytest.approx(arrow.xyann[0])  # down
    # pushing: the arrow is the gripper's motion, +y in v-push
    s = vpush_result.scene
    tr = sim.replay_trial(s, vpush_result.best.pose, 0, seed=0, mode="push", distance=0.02, record_every=5)
    ax = trial_figure(s, tr).axes[0]
    (arrow,) = [a for a in ax.get_children() if isinstance(a, Annotation)]
    assert "push" in [t.get_text() for t in ax.texts] and arrow.xy[1] > arrow.xyann[1]


def test_cli_shows_a_contradicted_bound_on_stderr_and_exits_1(tmp_path, cup_result, capsys):
    d = json.loads(cup_result.to_json())
    d["cages"][0]["energy"] *= 10          # a wrong "certified" bound: half of it still escapes
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    assert _cli("simulate", str(bad), "--trials", "2", "--energy-ratio", "0.5", "--quiet") == 1
    err = capsys.readouterr().err
    assert "CERTIFIED BOUND CONTRADICTED" in err and "ebcage.sim.replay_trial(" in err


@pytest.mark.parametrize("signal_error, word, status", [(KeyboardInterrupt, "interrupted", 130),
                                                         (Terminated, "terminated", 143)])
def test_interrupt_while_writing_says_what_was_written(tmp_path, cup_result, capsys, monkeypatch,
                                                       signal_error, word, status):
    """A Ctrl-C (130) or a SIGTERM (143, raised as ``Terminated``) between two outputs."""
    from ebcage.cli import simulate
    res = tmp_path / "cup.json"
    cup_result.to_json(res)

    def interrupted(*args, **kwargs):
        raise signal_error()
    monkeypatch.setattr(simulate, "plot_retention", interrupted)
    out, fig = tmp_path / "rows.json", tmp_path / "fig.png"
    assert _cli("simulate", str(res), "--trials", "1", "--energy-ratio", "3", "--out", str(out),
                "--plot", str(fig), "--quiet") == status
    err = capsys.readouterr().err
    assert f"{word}; wrote {out} only" in err and out.exists() and not fig.exists()


@pytest.mark.slow
@pytest.mark.timeout(300)
@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_stops_the_trials_at_once_with_exit_130(tmp_path, cup_result, jobs):
    import os
    import signal
    import subprocess
    import sys
    import time
    res = tmp_path / "cup.json"
    cup_result.to_json(res)
    # 2000 trials of 10 s simulated time: many minutes of work unless Ctrl-C stops it
    cmd = [sys.executable, "-m", "ebcage", "simulate", str(res), "--jobs", str(jobs), "--trials", "2000",
           "--energy-ratio", "0.5", "--out", str(tmp_path / "rows.json")]
    # a session of its own: the signal goes to the whole process group, as a terminal's Ctrl-C does
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    err = b""
    while b" 0/2000" not in err:  # the progress line says the trials (and the workers) have started
        chunk = p.stderr.read1(200)
        if not chunk:
            break
        err += chunk
    assert b" 0/2000" in err, err
    t0 = time.monotonic()
    os.killpg(p.pid, signal.SIGINT)
    out, rest = p.communicate(timeout=120)
    elapsed = time.monotonic() - t0
    err += rest
    assert p.returncode == 130, err
    assert elapsed < 20, elapsed
    assert b"Traceback" not in err and b"KeyboardInterrupt" not in err, err
    assert b"ebcage: interrupted; no result written" in err
    assert not (tmp_path / "rows.json").exists()
    # no worker left behind in the process group
    left = subprocess.run(["pgrep", "-g", str(p.pid)], capture_output=True, text=True).stdout.split()
    assert left == [], left


def test_gif_frames_are_the_trials_stills(cup, tmp_path):
    """A GIF redraws only what moves over the still figure (blitting), in one palette: its
    first and last frames are the stills of the trial's first and last recorded frames."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    from ebcage.plotting.simulation import save_video, trial_figure
    tr = sim.replay_trial(cup, REST, 0, seed=0, energy=CUP_U_STAR, ratio=3.0, duration=0.4, record_every=20)
    save_video(cup, tr, tmp_path / "t.gif", fps=10)
    gif = Image.open(tmp_path / "t.gif")
    assert gif.n_frames == 5  # 0.4 s at 10 frames per second, both ends
    frames = []
    for k, still in ((0, 0), (gif.n_frames - 1, -1)):
        gif.seek(k)
        frame = np.asarray(gif.convert("RGB"), int)
        canvas = FigureCanvasAgg(trial_figure(cup, tr, still))
        canvas.draw()
        drawn = np.asarray(canvas.buffer_rgba())[..., :3].astype(int)
        assert frame.shape == drawn.shape
        off = np.abs(frame - drawn).sum(-1)
        assert off.mean() < 1.0 and (off > 40).mean() < 0.002, (k, off.mean(), (off > 40).mean())
        frames.append(frame)
    assert (np.abs(frames[0] - frames[1]).sum(-1) > 40).mean() > 0.01  # the part moved
