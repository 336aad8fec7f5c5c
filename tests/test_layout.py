"""The package's structure: rooms, layering and size (issue 10).

The import-linter contract in pyproject.toml (run by `make test`) checks that every module
imports only from the rooms below it.  These tests check what it cannot see."""

import ast
import pathlib
import subprocess
import sys

import pytest

PKG = pathlib.Path(__file__).resolve().parents[1] / "src" / "ebcage"
MODULES = sorted(p for p in PKG.rglob("*.py"))
PRESENTATION = ("ebcage.plotting", "ebcage.report", "ebcage.studio")


def _name(path: pathlib.Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: pathlib.Path):
    """(imported module, line, inside a function?) of every import statement of a module."""
    tree = ast.parse(path.read_text())
    me = _name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno, in_function, None) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    anchor = package.split(".")[:len(package.split(".")) - (child.level - 1)]
                    base = ".".join(anchor + ([base] if base else []))
                out.append((base, child.lineno, in_function, [a.name for a in child.names]))
            visit(child, inside)

    visit(tree, False)
    return out


def test_nothing_outside_cli_imports_cli():
    # `python -m ebcage` (ebcage/__main__.py) is the command line itself
    bad = [(_name(p), line) for p in MODULES if not _name(p).startswith(("ebcage.cli", "ebcage.__main__"))
           for mod, line, _, _ in _imports(p) if mod == "ebcage.cli" or mod.startswith("ebcage.cli.")]
    assert bad == []


def test_presentation_is_imported_only_lazily_below_it():
    """Below cli, plotting and report are imported only inside convenience methods."""
    bad = []
    for p in MODULES:
        me = _name(p)
        if me.startswith(("ebcage.cli",) + PRESENTATION) or me == "ebcage":
            continue
        for mod, line, in_function, _ in _imports(p):
            if mod.startswith(PRESENTATION) and not in_function:
                bad.append((me, line, mod))
    assert bad == []


def test_no_names_taken_from_the_root_package():
    """`from . import X` inside the package only for submodules (and the compiled _core):
    the root package imports everything, so taking a name from it would hide a cycle."""
    bad = []
    for p in MODULES:
        if p == PKG / "__init__.py":
            continue
        for mod, line, _, names in _imports(p):
            if mod == "ebcage" and names is not None:
                for n in names:
                    if n != "_core" and not ((PKG / f"{n}.py").exists() or (PKG / n).is_dir()):
                        bad.append((_name(p), line, n))
    assert bad == []


def test_import_linter_contract_holds():
    lint = pathlib.Path(sys.executable).parent / "lint-imports"
    if not lint.exists():
        pytest.skip("import-linter is not installed")
    res = subprocess.run([str(lint), "--no-cache"], cwd=PKG.parents[1], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-3000:]


def test_import_ebcage_stays_light():
    """Heavy optional dependencies are imported only when used."""
    code = ("import sys, ebcage; heavy = {'trimesh', 'ezdxf', 'svgelements', 'yourdfpy', 'distributed', "
            "'dask', 'optuna', 'plotly', 'jinja2', 'pyarrow', 'pandas', 'ompl', 'pymunk', 'matplotlib', "
            "'starlette', 'uvicorn'}; "
            "print(sorted(heavy & set(sys.modules)))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "[]"
