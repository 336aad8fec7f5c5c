"""The package's tolerances live in one module, named, each with its reason (issue 23).

An AST scan of ``src/ebcage`` finds every float literal below 1e-3 outside
``ebcage.tolerances``: each must be one of the few allowed below (values that are not
tolerances), so a new ``1e-9`` written inline fails here and goes to the module with a name and
a reason instead.
"""

import ast
import math
from pathlib import Path

import ebcage
from ebcage import tolerances

PACKAGE = Path(ebcage.__file__).parent
MODULE = Path(tolerances.__file__)

#: (module, value): the float literals below 1e-3 that are not tolerances, with the reason
NOT_TOLERANCES = {
    ("options.py", 1e-6): "the smallest lambda the options accept (a range of a parameter, not a tolerance)",
    ("sim/model.py", 2e-4): "the time step of the perturbation trials (seconds; a setting of the simulation)",
}


def _module_level(tree: ast.Module):
    """(name, value node, the string right after it or None) of the module's top-level assignments."""
    body = tree.body
    for i, node in enumerate(body):
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            after = body[i + 1] if i + 1 < len(body) else None
            doc = after.value.value if isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant) \
                and isinstance(after.value.value, str) else None
            yield node.targets[0].id, node.value, doc


def _small_literals(path: Path):
    """(line, value) of every float literal 0 < |x| < 1e-3 in a source file (a unary minus included)."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Constant) and isinstance(node.value, float) and 0 < abs(node.value) < 1e-3:
            yield node.lineno, node.value


def test_no_tolerance_literal_is_left_outside_the_module():
    found, allowed_seen = [], set()
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == MODULE:
            continue
        rel = path.relative_to(PACKAGE).as_posix()
        for line, value in _small_literals(path):
            if (rel, value) in NOT_TOLERANCES:
                allowed_seen.add((rel, value))
            else:
                found.append(f"{rel}:{line}: {value!r}")
    assert not found, "tolerance literals outside ebcage.tolerances (name them there):\n" + "\n".join(found)
    # the allow-list holds nothing stale: each entry is still in its module
    assert allowed_seen == set(NOT_TOLERANCES), set(NOT_TOLERANCES) - allowed_seen


def test_the_scan_finds_a_literal_where_there_is_one(tmp_path):
    """The scan is not blind: an inline tolerance, and a negative one, are found."""
    probe = tmp_path / "probe.py"
    probe.write_text("x = 1.0\nif abs(x) <= 1e-9 * x:\n    y = -1e-12\n")
    assert [v for _, v in _small_literals(probe)] == [1e-9, 1e-12]


def test_every_constant_has_its_reason_and_is_used():
    tree = ast.parse(MODULE.read_text(encoding="utf-8"))
    constants = list(_module_level(tree))
    names = [name for name, _, _ in constants if name != "__all__"]
    assert names and sorted(names) == sorted(tolerances.__all__), "every constant is exported, nothing else"
    used = set()  # every name any other module of the package reads or imports
    for path in PACKAGE.rglob("*.py"):
        if path != MODULE:
            used.update(_names(path.read_text(encoding="utf-8")))
    for name, value, doc in constants:
        if name == "__all__":
            continue
        assert name.isupper(), name
        number = ast.literal_eval(value)
        numbers = number if isinstance(number, tuple) else (number,)   # a tuple: steps tried in turn
        assert numbers and all(isinstance(x, (int, float)) and math.isfinite(x) and x > 0 for x in numbers), name
        assert doc is not None and len(doc.split()) >= 8, f"{name} has no reason (a string right below it)"
        # the reason says its unit or scale: a unit, or what it is a fraction of
        assert any(w in doc.lower() for w in ("metres", "radians", "m^2", "m^3", "energy", "dimensionless", "fraction",
                                      "relative", "ulp", "seconds", "units", "/ this", "halvings", "1/4096")), name
        assert name in used, f"{name} is used nowhere in the package"


def _names(text: str):
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Name):
            yield node.id
        elif isinstance(node, ast.alias):
            yield node.asname or node.name


def test_the_option_defaults_that_are_tolerances_are_the_modules():
    from ebcage.importing.outlines import DEFAULT_GAP, DEFAULT_TOLERANCE
    from ebcage.results import symmetry_order
    assert DEFAULT_TOLERANCE is tolerances.CURVE_FLATNESS and DEFAULT_GAP is tolerances.ENDPOINT_GAP
    assert symmetry_order.__defaults__ == (tolerances.SYMMETRY_RTOL,)
