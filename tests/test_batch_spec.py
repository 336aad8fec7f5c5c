"""Batch files: the published schema and the loader agree; jobs, ids and seeds; one-line errors."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from ebcage.batch.spec import BatchSpec, job_seed
from ebcage.errors import EbcageError

SCHEMA = Path(__file__).resolve().parents[1] / "src" / "ebcage" / "data" / "schemas" / "batch.schema.json"

GOOD = [
    {"parts": ["hex"], "grippers": ["parallel-jaw"]},
    {"parts": "hex", "grippers": "parallel-jaw", "potentials": ["gravity", "push:direction=0,1"]},
    {"name": "n", "seed": 4, "replicates": 2, "parts": ["hex", "L:size=0.08"], "grippers": ["zymark"],
     "potentials": ["gravity"], "grid": {"gripper.opening": [0.1, 0.12], "samples": [10000, 20000],
                                         "part.size": [0.07], "filtration": ["sharp", "vertex"]},
     "options": {"samples": 5000, "copies": 1, "lambda": 1.5, "eps": None, "nu": 0.95, "periodic": True,
                 "threshold": 0.01, "top": 3, "max_memory": 2.0},
     "analyses": ["synth", "upper", "simulate"], "upper": {"time_limit": 5, "cages": 2},
     "simulate": {"mode": "perturb", "trials": 5, "ratios": [0.5]}, "out": "res", "job_timeout": 30},
    {"scenes": ["cup", "v-push"], "analyses": ["synth"]},
    {"parts": ["tri1"], "grippers": ["parallel-jaw"], "potentials": ["push:direction=0,1"],
     "analyses": ["push"], "push": {"directions": 3, "angle_limit": 0.5}, "grid": {"push.directions": [1, 3]}},
    {"parts": ["hex"], "grippers": ["parallel-jaw"],
     "cluster": {"kind": "slurm", "jobs": 2, "options": {"cores": 8, "memory": "16GB", "processes": 8}}},
]

BAD = [  # (batch, words the one-line error must contain)
    ({"parts": ["hex"], "gripers": ["parallel-jaw"]}, ["gripers", "did you mean 'grippers'"]),
    ({"parts": ["hex"]}, ["grippers"]),
    ({"grippers": ["parallel-jaw"], "scenes": ["cup"]}, ["parts"]),
    ({"parts": [], "grippers": ["parallel-jaw"]}, ["parts"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "options": {"sample": 10}}, ["sample", "did you mean 'samples'"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "options": {"samples": 0}}, ["options.samples"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "options": {"samples": "many"}}, ["options.samples"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "options": {"nu": 2}}, ["options.nu"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "options": {"filtration": "sharpp"}},
     ["options.filtration", "did you mean 'sharp'"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "analyses": ["synthh"]}, ["analyses[0]", "'synth'"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "analyses": ["synth", "push"]}, ["synth", "push"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "grid": {"sampels": [1]}}, ["sampels", "'samples'"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "grid": {"samples": []}}, ["grid.samples"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "grid": {"samples": 5}}, ["grid.samples"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "upper": {"time_limt": 3}}, ["time_limt", "'time_limit'"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "seed": -1}, ["seed"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "cluster": {"kind": "slurmm"}}, ["cluster.kind", "'slurm'"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "cluster": {"jobs": 2}}, ["cluster", "kind"]),
    ({"parts": ["hex"], "grippers": ["parallel-jaw"], "job_timeout": 0}, ["job_timeout"]),
]


@pytest.fixture(scope="module")
def validator():
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("batch", GOOD)
def test_good_batches_pass_schema_and_loader(batch, validator):
    assert list(validator.iter_errors(batch)) == []
    assert BatchSpec.from_dict(batch).jobs()


@pytest.mark.parametrize("batch,words", BAD)
def test_bad_batches_fail_schema_and_loader_naming_the_key(batch, words, validator):
    assert list(validator.iter_errors(batch)), "the schema accepts a batch the loader refuses"
    with pytest.raises(EbcageError) as e:
        BatchSpec.from_dict(batch)
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_product_ids_and_seeds():
    d = {"seed": 7, "parts": ["hex", "tri1", "L"], "grippers": ["parallel-jaw", "zymark"],
         "potentials": ["gravity"], "grid": {"gripper.opening": [0.12, 0.14]}, "options": {"samples": 10000}}
    jobs = BatchSpec.from_dict(d).jobs()
    assert len(jobs) == 3 * 2 * 2 and len({j.id for j in jobs}) == 12
    assert {j.gripper for j in jobs} == {f"{g}:opening={v}" for g in ("parallel-jaw", "zymark")
                                         for v in (0.12, 0.14)}
    assert all(j.seed == job_seed(j.id, 7) for j in jobs)
    # the id is the content: independent of the order of the lists and of the batch seed
    shuffled = dict(d, parts=["L", "hex", "tri1"], grippers=["zymark", "parallel-jaw"], seed=8,
                    grid={"gripper.opening": [0.14, 0.12]})
    other = BatchSpec.from_dict(shuffled).jobs()
    assert {j.id for j in other} == {j.id for j in jobs}
    by_id = {j.id: j for j in other}
    assert all(by_id[j.id].seed == job_seed(j.id, 8) != j.seed for j in jobs)
    # a grid value replaces a parameter given in the spec; repeated jobs collapse into one
    again = BatchSpec.from_dict(dict(d, grippers=["parallel-jaw:opening=0.12", "parallel-jaw"])).jobs()
    assert len(again) == 3 * 2
    # replicates are different jobs with different seeds
    rep = BatchSpec.from_dict(dict(d, replicates=2)).jobs()
    assert len(rep) == 24 and len({j.seed for j in rep}) == 24


def test_files_globs_and_digests(tmp_path):
    from ebcage.library import compose_scene
    for name in ("a", "b"):
        (tmp_path / "parts").mkdir(exist_ok=True)
        compose_scene("hex" if name == "a" else "L", "parallel-jaw", "gravity")
        (tmp_path / "parts" / f"{name}.json").write_text(json.dumps(
            compose_scene("hex" if name == "a" else "L", "parallel-jaw", "gravity").to_dict()))
    d = {"parts": ["parts/*.json", "tri1"], "grippers": ["parallel-jaw"]}
    jobs = BatchSpec.from_dict(d, base_dir=tmp_path).jobs()
    assert [j.part for j in jobs] == ["parts/a.json", "parts/b.json", "tri1"]
    ids = [j.id for j in jobs]
    (tmp_path / "parts" / "b.json").write_text(json.dumps(compose_scene("T", "parallel-jaw", "none").to_dict()))
    ids2 = [j.id for j in BatchSpec.from_dict(d, base_dir=tmp_path).jobs()]
    assert ids2[0] == ids[0] and ids2[1] != ids[1] and ids2[2] == ids[2]  # a changed file is a new job
    with pytest.raises(EbcageError, match=r"parts\[0\]: no file matches 'nothing/\*.json'"):
        BatchSpec.from_dict({"parts": ["nothing/*.json"], "grippers": ["parallel-jaw"]}, base_dir=tmp_path)
    with pytest.raises(EbcageError, match="grid parameter applies to library specs"):
        BatchSpec.from_dict(dict(d, grid={"part.size": [0.1]}), base_dir=tmp_path)


@pytest.mark.parametrize("text,words", [
    ("parts: [hex]\ngripers: [parallel-jaw]\n", ["b.yaml", "gripers", "did you mean 'grippers'"]),
    ("parts: [hex\n", ["b.yaml", "invalid YAML", "line"]),
    ("parts: [hex]\ngrippers: [parallel-jaw]\noptions: {samples: -3}\n", ["options.samples"]),
])
def test_cli_bad_batch_file_is_one_line_exit_2(tmp_path, text, words):
    (tmp_path / "b.yaml").write_text(text)
    p = subprocess.run([sys.executable, "-m", "ebcage", "batch", str(tmp_path / "b.yaml"), "--out",
                        str(tmp_path / "r")], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr
    for w in words:
        assert w in lines[0]
    assert not (tmp_path / "r").exists()


def test_cli_refuses_a_foreign_nonempty_folder(tmp_path):
    (tmp_path / "b.json").write_text(json.dumps({"parts": ["hex"], "grippers": ["parallel-jaw"]}))
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "precious.txt").write_text("keep")
    p = subprocess.run([sys.executable, "-m", "ebcage", "batch", str(tmp_path / "b.json"), "--out",
                        str(tmp_path / "r")], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "not empty" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert sorted(x.name for x in (tmp_path / "r").iterdir()) == ["precious.txt"]


def test_schema_lists_exactly_the_loaders_options():
    import re

    from ebcage.batch.spec import OPTION_KEYS
    from ebcage.options import ComplexOptions
    schema = json.loads(SCHEMA.read_text())
    assert set(schema["$defs"]["options"]["properties"]) == set(OPTION_KEYS)
    pattern = schema["properties"]["grid"]["propertyNames"]["pattern"]
    assert all(re.match(pattern, k) for k in OPTION_KEYS)
    # the defaults of a job are those of ebcage synth (ComplexOptions), not a copy of them
    job = BatchSpec.from_dict({"parts": ["hex"], "grippers": ["parallel-jaw"]}).jobs()[0]
    d = ComplexOptions()
    assert job.content["options"]["filtration"] == d.filtration and job.content["options"]["samples"] == d.samples
