"""The studio's protocol (issue 26) through Starlette's TestClient: the stages of an answer, the
certified energies equal to `ebcage synth` and `analyze` on the same options, bad fields get the
CLI's messages, refused runs say why, stale requests stop, saves never clobber, loads round-trip."""

import base64
import json
import warnings

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("plotly")

with warnings.catch_warnings():  # starlette's note that it prefers httpx2 to httpx
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient  # noqa: E402

from _urdf import two_finger  # noqa: E402
from ebcage import analyze, synthesize  # noqa: E402
from ebcage.cli import main  # noqa: E402
from ebcage.library import compose_scene, scenes  # noqa: E402
from ebcage.studio.compute import Engine  # noqa: E402
from ebcage.studio.server import create_app  # noqa: E402

OPTS = {"samples": 4000, "seed": 3, "escape_time": 1, "trials": 300}


def answer(ws, rid):
    """The messages of request ``rid`` up to its ``done``."""
    out = []
    while True:
        m = json.loads(ws.receive_text())
        if m.get("id") == rid:
            out.append(m)
            if m["type"] == "done":
                return out


@pytest.fixture()
def client(tmp_path):
    # starlette's test client addresses its WebSockets to the host "testserver"
    app = create_app({"scene": "v-push"}, root=tmp_path, allowed_hosts=("127.0.0.1", "testserver"))
    with TestClient(app, base_url="http://127.0.0.1:8765") as c:
        yield c


def test_page_and_assets_are_local(client):
    page = client.get("/").text
    assert "ebcage studio" in page
    srcs = [s.split('"')[1] for s in page.split("src=")[1:]] + [s.split('"')[1] for s in page.split("href=")[1:]]
    assert all(s.startswith(("/", "data:")) for s in srcs), srcs  # nothing from another host
    js = client.get("/plotly.js")
    assert js.status_code == 200 and "Plotly" in js.text[:5000] and len(js.text) > 1_000_000
    for name in ("studio.js", "studio.css", "common.js", "report.css"):
        assert client.get(f"/static/{name}").status_code == 200
    assert client.get("/static/../server.py").status_code == 404


def test_other_sites_are_refused(client):
    """Another site's page cannot drive the studio: a WebSocket from another origin is closed, and a
    request addressed to another host name (DNS rebinding) is refused."""
    from starlette.websockets import WebSocketDisconnect
    with pytest.raises(WebSocketDisconnect):
        with client.websocket_connect("/ws", headers={"origin": "http://evil.example"}) as ws:
            ws.receive_text()
    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:  # its own page
        ws.send_text(json.dumps({"type": "dance"}))
        assert json.loads(ws.receive_text())["type"] == "error"
    assert client.get("/", headers={"host": "evil.example"}).status_code == 400


def test_stages_and_synth_equality(client):
    scene = compose_scene("hex", "parallel-jaw:opening=0.11", "gravity")
    state = {"object": "hex", "gripper": "parallel-jaw:opening=0.11", "potential": "gravity", "options": OPTS}
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "run", "id": 1, "state": state}))
        msgs = answer(ws, 1)
    kinds = [m["type"] for m in msgs]
    assert kinds == ["fields", "scene", "slices", "pose", "complex", "escape", "robustness", "done"]
    by = {m["type"]: m for m in msgs}
    assert by["fields"]["errors"] == {}
    assert [p["name"] for p in by["fields"]["fields"]["gripper"]["params"]][0] == "opening"
    assert by["fields"]["fields"]["gripper"]["params"][0]["value"] == "0.11"
    res = synthesize(scene, samples=4000, seed=3)
    got = by["complex"]["cages"]
    assert len(got) == len(res.cages)
    for row, c in zip(got, res.cages):
        assert row["complete"] == c.complete
        if not c.complete:
            assert row["energy"] == pytest.approx(c.energy, rel=1e-7)
    # the slices' cages are certified lower bounds too, found without samples
    assert all(c["found_by"] == "slices" for c in by["slices"]["cages"])
    # the pose readout is analyze's lower bound there
    pose = by["scene"]["pose"]
    a = analyze(scene, pose, samples=4000, seed=3, upper=False)
    assert by["scene"]["free"] == a.collision_free
    if not a.collision_free:  # the default placement collides: the readout says so, and a free pose is asked
        assert by["complex"]["pose"]["lower"] is None and by["complex"]["pose"]["free"] is False
        pose = [float(v) for v in res.cages[0].pose]
        with client.websocket_connect("/ws") as ws:
            ws.send_text(json.dumps({"type": "run", "id": 2, "state": dict(state, pose=pose)}))
            by = {m["type"]: m for m in answer(ws, 2)}
        a = analyze(scene, pose, samples=4000, seed=3, upper=False)
    assert by["complex"]["pose"]["lower"] == pytest.approx(a.lower, rel=1e-9)
    esc = by["escape"]
    if esc["upper"] is not None:
        assert esc["upper"] >= esc["lower"] - 1e-9
    rob = by["robustness"]
    assert rob["trials"] == 300 and 0 <= rob["probability"] <= 1


def test_bad_fields_get_the_cli_messages(client, capsys):
    state = {"object": "hex", "gripper": "parallel-jaw:opening=-1,finger_width=abc", "potential": "gravity:g=0",
             "options": {"samples": "many", "noise": "1,2"}}
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "run", "id": 5, "state": state}))
        msgs = answer(ws, 5)
        assert [m["type"] for m in msgs] == ["fields", "done"]
        errors = msgs[0]["errors"]
        assert set(errors) == {"gripper.opening", "gripper.finger_width", "options.samples", "options.noise"}
        # the same line the CLI prints
        assert main(["synth", "--object", "hex", "--gripper", "parallel-jaw:opening=-1", "--quiet"]) == 2
        assert capsys.readouterr().err.strip() == f"ebcage: error: {errors['gripper.opening']}"
        # the potential's error once the gripper is fine; an unknown part name on its field
        ws.send_text(json.dumps({"type": "run", "id": 6, "state": dict(state, gripper="parallel-jaw", options=OPTS)}))
        got = answer(ws, 6)[0]
        assert got["errors"] == {"potential.g": "potential 'gravity': g must be > 0, got 0"}
        assert got["fields"]["potential"]["known"] == ["g"]
        ws.send_text(json.dumps({"type": "run", "id": 7, "state": dict(state, object="hexx", gripper="parallel-jaw")}))
        e = answer(ws, 7)[0]["errors"]
        assert "unknown part 'hexx' (did you mean 'hex'?)" in e["object"]
        # requests that are not JSON, or of an unknown type: an error message, and the server goes on
        ws.send_text("{not json")
        assert json.loads(ws.receive_text())["type"] == "error"
        ws.send_text(json.dumps({"type": "dance"}))
        assert "unknown request type" in json.loads(ws.receive_text())["message"]
        ws.send_text(json.dumps({"type": "run", "id": 8, "state": {"scene": "v-push", "options": OPTS}}))
        assert answer(ws, 8)[-1]["complete"] is True


def test_a_run_above_the_memory_limit_is_refused(client):
    state = {"scene": "cup", "options": {"samples": 50_000_000, "max_memory": 0.5}}
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "run", "id": 2, "state": state}))
        msgs = answer(ws, 2)
    kinds = [m["type"] for m in msgs]
    assert kinds == ["fields", "scene", "refused", "done"]
    assert "exceeds the limit 0.5 GB" in msgs[2]["reason"] and "take fewer samples" in msgs[2]["reason"]


def test_a_newer_request_makes_the_older_stale():
    """Engine level: stale() true after the slices stops the run there (nothing of it after)."""
    msgs = []
    state = {"scene": "cup", "options": OPTS}
    Engine().run(state, msgs.append, stale=lambda: any(m["type"] == "slices" for m in msgs))
    assert [m["type"] for m in msgs] == ["fields", "scene", "slices"]


def test_a_newer_request_over_the_socket_stops_the_older(client):
    """Two runs in a row: the first is dropped or stops at its next stage; only the second is answered."""
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "run", "id": 1, "state": {"scene": "cup", "options": OPTS}}))
        ws.send_text(json.dumps({"type": "run", "id": 2, "state": {"scene": "v-push", "options": OPTS}}))
        seen = []
        while True:
            m = json.loads(ws.receive_text())
            seen.append((m.get("id"), m["type"]))
            if m == {**m, "id": 2, "type": "done"}:
                break
    old = [t for i, t in seen if i == 1]
    assert "complex" not in old and "done" not in old
    assert [t for i, t in seen if i == 2][-3:] == ["escape", "robustness", "done"]


def test_pose_change_reuses_the_run_and_gives_analyze_bound():
    eng = Engine()
    state = {"scene": "v-gravity", "options": OPTS}
    eng.run(state, [].append)
    run = next(iter(eng._runs.values()))
    cc = run.complex
    scene = scenes.load("v-gravity")
    msgs = []
    cage = run.result.cages[0].pose
    pose = [float(cage[0]), float(cage[1]) + 0.002, float(cage[2]) + 0.05]
    eng.run(dict(state, pose=pose), msgs.append)
    assert next(iter(eng._runs.values())).complex is cc  # not rebuilt
    by = {m["type"]: m for m in msgs}
    a = analyze(scene, pose, samples=4000, seed=3, upper=False)
    if by["scene"]["free"]:
        assert by["complex"]["pose"]["lower"] == pytest.approx(a.lower, rel=1e-9)
        # the first answer is the slices' part of that bound: the readout only rises
        assert by["pose"]["pose"]["lower"] <= a.lower
    else:
        assert by["complex"]["pose"]["lower"] is None and not a.collision_free


def test_save_never_clobbers_and_load_round_trips(client, tmp_path):
    state = {"object": "L:size=0.07", "gripper": "zymark:opening=0.1", "potential": "gravity", "options": OPTS}
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "run", "id": 1, "state": state}))
        first = answer(ws, 1)
        for what, name in (("scene", "s.json"), ("result", "r.json"), ("report", "r.html")):
            ws.send_text(json.dumps({"type": "save", "what": what, "path": name}))
            m = json.loads(ws.receive_text())
            assert m["type"] == "saved", m
        png = base64.b64encode(b"\x89PNG\r\n\x1a\n" + b"0" * 20).decode()
        ws.send_text(json.dumps({"type": "save", "what": "png", "path": "f.png", "data": png}))
        assert json.loads(ws.receive_text())["type"] == "saved"
        before = (tmp_path / "s.json").read_text()
        ws.send_text(json.dumps({"type": "save", "what": "scene", "path": "s.json"}))
        m = json.loads(ws.receive_text())
        assert m["type"] == "save-error" and "exists; tick 'overwrite'" in m["message"]
        ws.send_text(json.dumps({"type": "save", "what": "png", "path": "x.png", "data": "bm90IGEgcG5n"}))
        assert "not a PNG" in json.loads(ws.receive_text())["message"]
        ws.send_text(json.dumps({"type": "save", "what": "scene", "path": "s.txt"}))
        assert "unsupported format" in json.loads(ws.receive_text())["message"]
        assert (tmp_path / "s.json").read_text() == before
        assert json.loads((tmp_path / "r.json").read_text())["samples"] == 4000
        assert "ebcage-data" in (tmp_path / "r.html").read_text()
        # load the scene back: its library specs come back (sliders), and the run gives the same cages
        for name in ("s.json", "r.json"):
            ws.send_text(json.dumps({"type": "load", "path": name, "as": "scene"}))
            m = json.loads(ws.receive_text())
            assert m["type"] == "loaded"
            assert m["state"]["object"] == "L:size=0.07" and m["state"]["gripper"] == "zymark:opening=0.1"
            again = dict(m["state"], options=dict(OPTS, **m["state"].get("options", {})))
            ws.send_text(json.dumps({"type": "run", "id": 9, "state": again}))
            msgs = answer(ws, 9)
            cages = next(x for x in msgs if x["type"] == "complex")["cages"]
            old = next(x for x in first if x["type"] == "complex")["cages"]
            assert [c["energy"] for c in cages] == [c["energy"] for c in old]
        ws.send_text(json.dumps({"type": "load", "path": "nope.json", "as": "scene"}))
        m = json.loads(ws.receive_text())
        assert m["type"] == "load-error" and "nope.json" in m["message"]
        ws.send_text(json.dumps({"type": "load", "path": "nope.stl", "as": "part"}))
        assert json.loads(ws.receive_text())["type"] == "load-error"


def test_cli_starts_a_result_file_with_its_options(tmp_path, monkeypatch):
    """`ebcage studio RESULT.json`: the page starts with the result's scene and its run's options."""
    import ebcage.studio.server as server
    res = synthesize(scenes.load("v-push"), samples=3000, seed=5)
    res.to_json(tmp_path / "r.json")
    started = {}
    monkeypatch.setattr(server, "serve", lambda initial, **kw: started.update(initial=initial, **kw))
    assert main(["studio", str(tmp_path / "r.json"), "--seed", "6", "--no-browser"]) == 0
    assert started["initial"]["scene"] == str(tmp_path / "r.json") and started["open_browser"] is False
    assert started["initial"]["options"] == {"samples": 3000, "seed": 6, "slices": 90, "threshold": 0.0}


def test_cli_refuses_a_bad_start(capsys):
    assert main(["studio", "nosuch", "--no-browser"]) == 2
    assert capsys.readouterr().err.startswith("ebcage: error: no scene file 'nosuch'")
    assert main(["studio", "--object", "hex", "--no-browser"]) == 2
    assert main(["studio", "cup", "--port", "70000", "--no-browser"]) == 2
    import socket
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen(1)
    try:
        assert main(["studio", "cup", "--port", str(taken.getsockname()[1]), "--no-browser"]) == 2
        assert "cannot listen on 127.0.0.1" in capsys.readouterr().err
    finally:
        taken.close()


def test_potential_fields_come_from_the_spec_grammar():
    from ebcage.studio.state import StudioState, describe_potential
    d = describe_potential("push:direction=0,1,force=2")
    assert [(o["name"], o["value"]) for o in d["options"]] == [("direction", "0,1"), ("force", "2")]
    assert {"friction", "gripper_mass"} <= set(d["known"])
    assert describe_potential("none")["known"] == []
    _, errors = StudioState.from_request({"scene": "cup", "potential": "push:forse=2"}).build()
    assert errors == {"potential.forse": "potential 'push': unknown parameter 'forse' (did you mean 'force'?); "
                                         "parameters: direction, force, friction, gripper_mass, g"}
    _, errors = StudioState.from_request({"scene": "cup", "potential": "gravityy"}).build()
    assert "unknown potential 'gravityy'" in errors["potential"]


def test_file_spec_fields_come_from_the_spec(tmp_path):
    from ebcage.studio.state import StudioState, describe_spec
    d = describe_spec("hand.urdf:opening=0.06,height=0.01", "gripper")
    assert d["kind"] == "file" and [o["name"] for o in d["options"]] == ["opening", "height"]
    poly = tmp_path / "part.wkt"
    poly.write_text("POLYGON ((0 0, 3 0, 3 2, 0 2, 0 0))")
    st = StudioState.from_request({"object": f"{poly}:units=cm,bogus=1", "gripper": "parallel-jaw"})
    _, errors = st.build()
    key, = errors
    assert key in ("object.bogus", "object") and "bogus" in errors[key]
    st = StudioState.from_request({"object": f"{poly}:units=cm", "gripper": "parallel-jaw"})
    scene, errors = st.build()
    assert errors == {} and np.ptp(scene.polygon[:, 0]) == pytest.approx(0.03)


HAND = two_finger()


def test_a_file_grippers_options_come_from_its_loader(tmp_path):
    """The fields of a URDF gripper: the options its spec gives, and the ones its loader lists
    (closure, joints, plane, ... as the loader names them), so a new loader option appears without a
    studio change."""
    pytest.importorskip("yourdfpy")
    from ebcage.studio.state import StudioState, describe_spec
    hand = tmp_path / "hand.urdf"
    hand.write_text(HAND)
    d = describe_spec(f"{hand}:opening=0.12,height=0.01", "gripper")
    assert [o["name"] for o in d["options"]] == ["opening", "height"]
    assert {"opening", "closure", "joints", "plane", "height"} <= set(d["known"])
    scene, errors = StudioState.from_request({"object": "hex", "gripper": f"{hand}:opening=0.12,height=0.01"}).build()
    assert errors == {} and len(scene.gripper) == 3
    _, errors = StudioState.from_request({"object": "hex", "gripper": f"{hand}:opening=0.12,heigth=0.01"}).build()
    assert list(errors) == ["gripper.heigth"] and "did you mean 'height'?" in errors["gripper.heigth"]
