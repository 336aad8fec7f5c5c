"""Issue 25, one clean line for everything else: bad GeoJSON, scheduler addresses, results
folders that cannot be written or hold foreign or corrupt tables, coordinates too large for the
arithmetic, strings as coordinates, an empty --out, and API misuses raising the package's own
errors.  Each: one line of ebcage's, exit 2, no warning before it."""

import contextlib
import json

import numpy as np
import pytest

import ebcage
from _cli import call as _run  # in this process: the refusals are the point
from _cli import one_job_results
from _cli import refused as _refused
from _cli import run as _real_run  # the real process, once per file
from ebcage.errors import EbcageError


def _deep(n):
    return '{"type": "GeometryCollection", "geometries": [' * n + "]}" * n


@pytest.mark.parametrize("text, words", [
    ('{"type": "FeatureCollection", "features": []}', ["no geometry"]),
    ('{"type": "GeometryCollection", "geometries": []}', ["no polygon"]),
    ('{"type": "FeatureCollection", "features": 5}', ["must be a list"]),
    ('{"type": "Bogus", "coordinates": []}', ["Unknown geometry type"]),
    ('[1, 2]', ["not valid GEOJSON"]),
    (_deep(5000), ["nested too deeply"]),
    ('{"type": "Polygon", "coordinates": [[["a", "b"], [1, 0], [1, 1], [0, 0]]]}', ["not valid GEOJSON"]),
    ('{"type": "Polygon", "coordinates": [[[0, 0], [1e300, 0], [1e300, 1e300], [0, 0]]]}', ["1e+300"]),
])
def test_bad_geojson_is_one_line(tmp_path, text, words):
    pytest.importorskip("shapely")
    (tmp_path / "p.geojson").write_text(text)
    _refused(_run("synth", "--object", "p.geojson", "--gripper", "parallel-jaw", "--samples", "20000", "--quiet",
                  cwd=tmp_path), *words)


def _scene(gripper_polygon):
    return {"name": "s", "object": {"polygon": [[0, 0], [0.02, 0], [0.02, 0.02], [0, 0.02]]},
            "gripper": {"polygons": [gripper_polygon]}, "potential": {"kind": "none"}}


@pytest.mark.parametrize("polygon, words", [
    ([[0.05, -0.05], [1e300, -0.05], [1e300, 0.05], [0.05, 0.05]], ["1e+300", "too large"]),
    ([[0.05, -0.05], ["0.06", -0.05], [0.06, 0.05], [0.05, 0.05]], ["not strings"]),
])
def test_coordinates_too_large_or_strings_are_refused(tmp_path, polygon, words):
    (tmp_path / "s.json").write_text(json.dumps(_scene(polygon)))
    _refused(_run("synth", tmp_path / "s.json", "--samples", "20000", "--quiet"), *words)


@pytest.mark.parametrize("pose", [["1e308", "0", "0"], ["0", "0", "1e300"], ["-1e200", "1", "0"], ["1e151", "0", "0"]])
def test_a_pose_too_large_is_refused(pose):
    _refused(_run("analyze", "cup", "--pose", *pose, "--samples", "20000", "--quiet"), "too large")


@pytest.mark.parametrize("args", [
    ["synth", "cup", "--samples", "20000", "--out", ""],
    ["synth", "cup", "--samples", "20000", "--save-scene", ""],
    ["batch", "b.json", "--out", ""],
])
def test_an_empty_output_name_is_refused(tmp_path, args):
    (tmp_path / "b.json").write_text(json.dumps({"parts": ["tri1"], "grippers": ["parallel-jaw"]}))
    _refused(_run(*args, cwd=tmp_path), "empty")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.json"]


@pytest.mark.parametrize("address", ["garbage", "", "http://example.invalid:80", "tcp://host", "tcp://h:99999",
                                     "tcp://a b:1"])
def test_scheduler_addresses_are_validated_before_connecting(tmp_path, address):
    pytest.importorskip("distributed")
    (tmp_path / "b.json").write_text(json.dumps({"parts": ["tri1"], "grippers": ["parallel-jaw"]}))
    _refused(_run("batch", tmp_path / "b.json", "--out", tmp_path / "r", "--scheduler", address, "--quiet"),
             "not a Dask scheduler address")
    from ebcage.batch.run import check_scheduler_address
    for good in ("tcp://127.0.0.1:8786", "127.0.0.1:8786", "tls://sched.example.org:8786", "tcp://[::1]:8786"):
        assert check_scheduler_address(good) == good


@contextlib.contextmanager
def _server(kind):
    """A TCP address on 127.0.0.1 where no Dask scheduler is: a web server answering every request
    with 400 (a dashboard port, a proxy), a socket that accepts and never answers, or nothing at all."""
    import socket
    import threading
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    stop = threading.Event()

    def answer():
        sock.settimeout(0.2)
        while not stop.is_set():
            try:
                conn, _ = sock.accept()
            except OSError:
                continue
            with conn:
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\nconnection: close\r\ncontent-length: 0\r\n\r\n")
    thread = threading.Thread(target=answer, daemon=True)
    if kind == "http":
        sock.listen()
        thread.start()
    elif kind == "silent":
        sock.listen()  # the kernel completes the handshake; nobody ever reads or writes
    else:
        sock.close()   # a free port: connections are refused
    try:
        yield f"tcp://127.0.0.1:{port}"
    finally:
        stop.set()
        if thread.is_alive():
            thread.join()
        sock.close()


@pytest.mark.parametrize("kind, words", [("http", ["what answers there is not a Dask scheduler"]),
                                         ("silent", ["no answer within 3 s", "--connect-timeout"]),
                                         ("none", ["nothing listens there"])])
def test_a_scheduler_address_without_a_scheduler_is_one_line(tmp_path, kind, words):
    """No "out of memory" (a web server's reply read as a Dask frame size), no traceback: one line
    naming the address and what to do, after at most --connect-timeout of trying."""
    pytest.importorskip("distributed")
    (tmp_path / "b.json").write_text(json.dumps({"parts": ["tri1"], "grippers": ["parallel-jaw"]}))
    with _server(kind) as address:
        err = _refused(_run("batch", tmp_path / "b.json", "--out", tmp_path / "r", "--scheduler", address,
                            "--connect-timeout", "3", "--quiet"), address, "leave out --scheduler", *words)
    assert "memory" not in err
    assert not (tmp_path / "r").exists()    # no empty results folder left behind
    if kind == "http":  # optimize connects through the same code
        pytest.importorskip("optuna")
        with _server(kind) as address:
            _refused(_run("optimize", "--gripper", "parallel-jaw", "--param", "opening=0.11:0.16", "--trials", "2",
                          "--scheduler", address, "--connect-timeout", "3", "--quiet"), address, *words)


def test_connect_timeout_must_be_positive(tmp_path):
    (tmp_path / "b.json").write_text(json.dumps({"parts": ["tri1"], "grippers": ["parallel-jaw"]}))
    _refused(_real_run("batch", tmp_path / "b.json", "--out", tmp_path / "r", "--scheduler", "tcp://127.0.0.1:1",
                  "--connect-timeout", "0"), "--connect-timeout must be positive")
    from ebcage.batch.run import run
    with pytest.raises(EbcageError, match="connect_timeout must be positive"):
        run({"parts": ["tri1"], "grippers": ["parallel-jaw"]}, out=tmp_path / "api", connect_timeout=-1)
    assert not (tmp_path / "r").exists() and not (tmp_path / "api").exists()


def test_batch_out_that_cannot_be_created_is_one_line(tmp_path):
    pytest.importorskip("pyarrow")
    (tmp_path / "b.json").write_text(json.dumps({"parts": ["tri1"], "grippers": ["parallel-jaw"]}))
    (tmp_path / "file").write_text("x")
    for out in ("/proc/ebcage-results", tmp_path / "file" / "r"):
        _refused(_run("batch", tmp_path / "b.json", "--out", out, "--quiet"))


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return one_job_results(tmp_path_factory.mktemp("batch"), "b.json")


def _garbage(path):
    path.write_bytes(b"not parquet at all")


def _foreign(path):
    import pyarrow as pa
    import pyarrow.parquet as pq
    pq.write_table(pa.table({"x": [1, 2]}), path)


def _wrong_type(path):
    import pyarrow as pa
    import pyarrow.parquet as pq
    t = pq.read_table(path)
    i = t.schema.get_field_index("job_id")
    pq.write_table(t.set_column(i, "job_id", pa.array(range(len(t)), type=pa.int64())), path)


@pytest.mark.parametrize("table", ["jobs.parquet", "cages.parquet"])
@pytest.mark.parametrize("spoil, words", [(_garbage, ["not a readable Parquet table"]),
                                          (_foreign, ["not an ebcage batch table"]),
                                          (_wrong_type, ["column 'job_id'"])])
def test_a_corrupt_or_foreign_table_names_the_file(results, tmp_path, table, spoil, words):
    import shutil
    folder = tmp_path / "results"
    shutil.copytree(results / "results", folder)
    spoil(folder / table)
    for args in (["batch", "--summary", folder], ["batch", results / "b.json", "--out", folder, "--quiet"],
                 ["report", folder, "--out", tmp_path / "r.html"]):
        _refused(_run(*args), table, *words)
    assert not (tmp_path / "r.html").exists()


# ------------------------------------------------------------------ the API
@pytest.fixture(scope="module")
def cup_result(cup):
    return ebcage.synthesize(cup, samples=20_000, seed=0)


@pytest.mark.parametrize("name, call, words", [
    ("Scene(source=5)", lambda c, r: ebcage.Scene(polygon=c.polygon, gripper=c.gripper, source=5), "source"),
    ("penetration_depth NaN", lambda c, r: c.penetration_depth(np.array([[np.nan, 0.0, 0.0]])), "finite"),
    ("collision_free inf", lambda c, r: c.collision_free(np.array([[0.0, np.inf, 0.0]])), "finite"),
    ("penetration_depth 1e300", lambda c, r: c.penetration_depth(np.array([[1e300, 0.0, 0.0]])), "too large"),
    ("report x.txt", lambda c, r: r.report("x.txt"), "unsupported format"),
    ("compose max_vertices -1", lambda c, r: __import__("ebcage.importing", fromlist=["x"]).compose_scene(
        "hex", "parallel-jaw", max_vertices=-1), "max_vertices"),
    ("synthesize top -1", lambda c, r: ebcage.synthesize(c, samples=20_000, top=-1), "top"),
    ("synthesize threads -1", lambda c, r: ebcage.synthesize(c, samples=20_000, threads=-1), "threads"),
    ("batch job_timeout -1", lambda c, r: __import__("ebcage.batch", fromlist=["x"]).run(
        {"parts": ["tri1"], "grippers": ["parallel-jaw"]}, out="never-made", job_timeout=-1), "job_timeout"),
    ("batch threads 0", lambda c, r: __import__("ebcage.batch", fromlist=["x"]).run(
        {"parts": ["tri1"], "grippers": ["parallel-jaw"]}, out="never-made", threads=0), "threads"),
])
def test_api_misuses_raise_the_package_errors(cup, cup_result, tmp_path, monkeypatch, name, call, words):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(EbcageError, match=words):
        call(cup, cup_result)
    assert list(tmp_path.iterdir()) == []


def test_slice_graph_lower_bound_of_nan(cup):
    cc = ebcage.CageComplex(cup, ebcage.ComplexOptions(samples=20_000, slices=8))
    graph = cc.slice_graph() if callable(getattr(cc, "slice_graph", None)) else None
    if graph is None:
        pytest.skip("no slice graph on this complex")
    with pytest.raises(EbcageError, match="finite"):
        graph.lower_bound(np.array([[np.nan, 0.0, 0.0]]))
