"""One grammar for ``key=value,...`` option lists: library specs and file specs read them alike."""
import pytest

from ebcage import library
from ebcage.errors import ParameterError
from ebcage.importing import split_file_spec
from ebcage.importing._options import Options


@pytest.mark.parametrize("options, words", [
    ("", "nothing after ':'"),
    ("opening=0.1,opening=0.2", "'opening' given twice"),
    ("=0.1", "name before '='"),
    ("0.1", "expected key=value after ':', got '0.1'"),
    ("opening=0.1,,height=0.01", "expected key=value after ':', got ''"),
])
def test_library_and_file_specs_refuse_the_same_lists(options, words):
    with pytest.raises(ParameterError, match=words) as from_library:
        library.parse_gripper_spec(f"parallel-jaw:{options}")
    with pytest.raises(ParameterError, match=words) as from_file:
        split_file_spec(f"hand.urdf:{options}")
    assert str(from_library.value).startswith("gripper 'parallel-jaw': ")
    assert str(from_file.value).startswith("hand.urdf: ")


def test_values_continue_over_commas_in_both():
    assert split_file_spec("part.svg:offset=0.01, 0,scale=2 , units-x=mm") == \
        ("part.svg", {"offset": "0.01,0", "scale": "2", "units_x": "mm"})
    p = library.parse_potential_spec("push:direction=3, 4,force=2")
    assert p.direction == pytest.approx((0.6, 0.8)) and p.force == 2.0


@pytest.mark.parametrize("raw, words", [
    ("0", "scale must be positive, got 0.0"), ("-2", "positive"), (0, "positive"),
    ("nan", "finite"), ("1e400", "finite"), ("wide", "must be a number, got 'wide'"),
    (True, "must be a number, got True"), ([1.0], "must be a number"),
])
def test_file_spec_numbers_are_checked_like_every_number(raw, words):
    with pytest.raises(ParameterError, match=words):
        Options({"scale": raw}, "object part.svg").number("scale", positive=True)


def test_file_spec_numbers_accept_text_and_json_values():
    opts = Options({"scale": "1e-3", "mass": 2, "gap": "0"}, "object part.svg")
    assert opts.number("scale", positive=True) == 0.001
    assert opts.number("mass", positive=True) == 2.0
    assert opts.number("gap", nonnegative=True) == 0.0
    assert opts.number("density", 5.0) == 5.0
    with pytest.raises(ParameterError, match="gap must be non-negative, got -1.0"):
        Options({"gap": "-1"}, "object part.svg").number("gap", nonnegative=True)


@pytest.mark.parametrize("raw, words", [
    ("-1", "stable_pose must be non-negative, got -1"), ("1.5", "must be an integer, got '1.5'"),
    (2.0, "must be an integer, got 2.0"), (True, "must be an integer, got True"),
])
def test_file_spec_integers_are_checked_like_every_integer(raw, words):
    with pytest.raises(ParameterError, match=words):
        Options({"stable_pose": raw}, "object part.stl").integer("stable_pose", 0)


def test_file_spec_integers_and_choices_accept_text_and_json_values():
    opts = Options({"stable_pose": "3", "max_vertices": 0, "units": "mm"}, "object part.stl")
    assert (opts.integer("stable_pose", 0), opts.integer("max_vertices"), opts.integer("index", 7)) == (3, 0, 7)
    assert opts.units() == 1e-3
    with pytest.raises(ParameterError, match=r"units must be one of m, mm, cm, in, got 'inch' \(did you mean 'in'"):
        Options({"units": "inch"}, "object part.stl").units()
