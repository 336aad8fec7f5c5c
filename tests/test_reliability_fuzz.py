"""Issue 25, a fuzz test of the importers: seeded random mutations (truncations, byte flips,
spliced junk, huge declared counts) of part and gripper files the test writes, each imported by
``ebcage import``: the run succeeds or ends with one line of ebcage's and exit 2; never a
traceback, a warning or another exit status.  Bounded by counts (cases per format), not time."""

import io
import json
import random
import warnings

import numpy as np
import pytest

from ebcage.cli import main

trimesh = pytest.importorskip("trimesh")
shapely = pytest.importorskip("shapely")

CASES = 14  # mutations per file and role


def _meshes():
    box = trimesh.creation.box([0.03, 0.02, 0.015])
    out = {}
    for suffix, kind in (("stl", "stl"), ("ascii.stl", "stl_ascii"), ("obj", "obj"), ("ply", "ply"), ("off", "off"),
                         ("glb", "glb")):
        out[suffix] = box.export(file_type=kind)
    out["obj"] = "mtllib m.mtl\nusemtl red\n" + (out["obj"].decode() if isinstance(out["obj"], bytes) else out["obj"])
    return {k: v.encode() if isinstance(v, str) else v for k, v in out.items()}


def _outlines():
    square = shapely.Polygon([(0, 0), (30, 0), (30, 20), (0, 20)]).difference(shapely.Point(15, 10).buffer(4, 8))
    out = {"wkt": square.wkt.encode(),
           "geojson": json.dumps({"type": "FeatureCollection", "features": [
               {"type": "Feature", "properties": {}, "geometry": shapely.geometry.mapping(square)}]}).encode(),
           "svg": (b'<svg xmlns="http://www.w3.org/2000/svg" width="30mm" height="20mm" viewBox="0 0 30 20">'
                   b'<path d="M 0 0 L 30 0 L 30 20 L 0 20 Z"/><circle cx="15" cy="10" r="4"/></svg>')}
    try:
        import ezdxf
    except ImportError:
        return out
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (30, 0), (30, 20), (0, 20)], close=True)
    msp.add_circle((15, 10), 4)
    buf = io.StringIO()
    doc.write(buf)
    out["dxf"] = buf.getvalue().encode()
    return out


def _huge_counts(name, data):
    """The file with a declared count (faces, vertices, elements) made enormous, where it has one."""
    if name == "stl":
        return data[:80] + (2 ** 32 - 1).to_bytes(4, "little") + data[84:]
    if name == "ply":
        return data.replace(b"element face 12", b"element face 4000000000", 1)
    if name == "off":
        lines = data.split(b"\n")
        for i, line in enumerate(lines[:3]):
            if len(line.split()) == 3:
                lines[i] = b"99999999999 99999999999 0"
                break
        return b"\n".join(lines)
    if name == "obj":
        return data + b"\nf 1 2 99999999999\nv 1e308 1e308 1e308\n"
    if name == "geojson":
        return data.replace(b"[[", b"[[[[[[[[" * 3, 1)
    if name == "dxf":
        return data.replace(b"\n 90\n4\n", b"\n 90\n2000000000\n", 1)
    return data + b"9" * 4096


def _mutations(name, data, rng):
    yield "as written", data
    yield "huge counts", _huge_counts(name, data)
    yield "empty", b""
    for k in range(CASES - 3):
        kind = k % 4
        b = bytearray(data)
        if kind == 0:    # truncated
            yield f"truncated {k}", bytes(b[:rng.randrange(1, max(2, len(b)))])
        elif kind == 1:  # bytes flipped
            for _ in range(rng.randint(1, 12)):
                i = rng.randrange(len(b))
                b[i] = rng.randrange(256)
            yield f"flipped {k}", bytes(b)
        elif kind == 2:  # a stretch of junk spliced in
            i = rng.randrange(len(b))
            yield f"spliced {k}", bytes(b[:i]) + bytes(rng.randrange(256) for _ in range(rng.randint(1, 64))) + \
                bytes(b[i:])
        else:            # digits replaced by huge or odd numbers
            text = bytes(b)
            for digit in rng.sample(b"0123456789", 2):
                text = text.replace(bytes([digit]), rng.choice([b"1e308", b"-0", b"nan", b"99999999999"]), 3)
            yield f"numbers {k}", text


def _files():
    out = dict(_meshes())
    out.update(_outlines())
    return out


@pytest.mark.parametrize("name", sorted(_files()))
@pytest.mark.parametrize("role", ["object", "gripper"])
def test_importing_mutated_files_gives_one_line_or_a_scene(tmp_path, capsys, name, role):
    data = _files()[name]
    rng = random.Random(f"{name}-{role}")
    suffix = name.split(".")[-1]
    outcomes = {0: 0, 2: 0}
    for k, (what, mutated) in enumerate(_mutations(suffix, data, rng)):
        path = tmp_path / f"f{k}.{suffix}"
        path.write_bytes(mutated)
        (tmp_path / "m.mtl").write_bytes(mutated[:200])  # the OBJ's material: never needed, never read
        out = tmp_path / f"s{k}.json"
        other = ["--gripper", "parallel-jaw:opening=0.08"] if role == "object" else ["--object", "tri1"]
        with warnings.catch_warnings(record=True) as caught, np.errstate(all="warn"):
            warnings.simplefilter("always")
            rc = main(["import", f"--{role}", str(path), *other, "--out", str(out)])
        err = capsys.readouterr().err
        assert rc in (0, 2), (what, rc, err)
        caught = [w for w in caught if not issubclass(w.category, UserWarning) or "units" not in str(w.message)]
        assert caught == [], (what, [str(w.message) for w in caught])
        if rc == 2:
            assert err.count("\n") == 1 and err.startswith("ebcage: error:"), (what, err)
            assert not out.exists()
        else:
            assert json.loads(out.read_text())["object"]["polygon"], what
        outcomes[rc] += 1
    assert outcomes[0] >= 1 and outcomes[2] >= 1, outcomes  # the file as written imports, the empty one does not
