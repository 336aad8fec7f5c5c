"""MkDocs hooks of the documentation site (``hooks:`` in mkdocs.yml): the pages that are written
from the code, so that they can never drift from it.

- ``reference/cli.md``: every command of ``ebcage.cli.build_parser()``, its usage and its options;
- ``reference/api/*.md``: one page per room of the package (``::: module`` blocks for mkdocstrings),
  found by walking ``src/ebcage`` (a new module is documented without anyone listing it);
- ``images/architecture.svg``: the rooms and what may import what, drawn from the import-linter
  contract in pyproject.toml;
- ``changelog.md``: the repository's CHANGELOG.md;
- ``reference/schemas/*.json``: the package's JSON Schemas, for the file-formats page;
- the nav's "Guides" section: every ``docs/guide/*.md`` page not already placed elsewhere.

The functions other than the ``on_*`` hooks are used by the tests too (tests/test_docs_site.py).
"""

from __future__ import annotations

import argparse
import html
import re
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "ebcage"
DOCS = ROOT / "docs"

#: Rooms documented elsewhere than the API reference, with the reason.
NOT_IN_API = {"cli": "the command line has its own reference, written from the parser",
              "examples": "scripts that draw the figures of the docs (`python -m ebcage.examples.NAME`)",
              "__main__": "`python -m ebcage`, the command line"}

def _importable() -> None:
    """Make ``import ebcage`` work: the installed package, else this checkout's sources."""
    try:
        import ebcage  # noqa: F401
    except ImportError:
        sys.path.insert(0, str(ROOT / "src"))


# --- the command-line reference -------------------------------------------------------------

def _subparsers(parser: argparse.ArgumentParser) -> Optional[argparse._SubParsersAction]:
    return next((a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)


def _cell(text: str) -> str:
    """Text for a Markdown table cell: pipes escaped, angle brackets as entities."""
    return html.escape(" ".join(text.split()), quote=False).replace("|", "\\|")


def _option_rows(parser: argparse.ArgumentParser) -> List[Tuple[str, str]]:
    formatter = parser._get_formatter()
    rows = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)) or action.help == argparse.SUPPRESS:
            continue
        if action.option_strings:
            metavar = formatter._format_args(action, action.dest.upper()) if action.nargs != 0 else ""
            flags = ", ".join(f"{s} {metavar}".strip() for s in action.option_strings)
        else:
            flags = formatter._metavar_formatter(action, action.dest)(1)[0]
        rows.append((flags, formatter._expand_help(action) if action.help else ""))
    return rows


def cli_markdown() -> str:
    """The command-line reference, from the parser itself."""
    _importable()
    from ebcage.cli import build_parser
    parser = build_parser()
    sub = _subparsers(parser)
    assert sub is not None, "ebcage's parser has no commands"
    helps = {a.dest: a.help for a in sub._choices_actions}
    out = ["# Command line\n",
           "This page is written from `ebcage`'s own argument parser when the site is built, so it is "
           "what `ebcage COMMAND --help` prints, arranged as tables. The tutorials show the commands "
           "at work; [Choose synth's options](../how-to/synth-options.md) explains the options of the "
           "synthesis at more length.\n",
           "| command | what it does |\n|---|---|\n"
           + "".join(f"| [`ebcage {n}`](#ebcage-{n}) | {_cell(h or '')} |\n" for n, h in helps.items())]
    for name, p in sub.choices.items():
        out.append(f"## ebcage {name}\n")
        if p.description:
            out.append(_cell(p.description) + "\n")
        out.append("```text\n" + p.format_usage().strip() + "\n```\n")
        rows = _option_rows(p)
        if rows:
            out.append("| argument | meaning |\n|---|---|\n"
                       + "".join(f"| `{_cell(f)}` | {_cell(h)} |\n" for f, h in rows))
        if p.epilog:
            out.append(_cell(p.epilog) + "\n")
    return "\n".join(out)


# --- the API reference ----------------------------------------------------------------------

def public_modules() -> List[str]:
    """Dotted names of the package's public modules (no segment starts with ``_``), by walking the
    source tree (nothing is imported)."""
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if any(p.startswith("_") for p in parts[1:]) or len(parts) > 1 and parts[1] in NOT_IN_API:
            continue
        names.append(".".join(parts))
    return names


def api_rooms() -> Dict[str, List[str]]:
    """The API reference's pages: room name -> its public modules (the room's own first)."""
    rooms: Dict[str, List[str]] = {}
    for name in public_modules():
        if name == "ebcage":
            continue
        rooms.setdefault(name.split(".")[1], []).append(name)
    return rooms


def api_index_markdown() -> str:
    _importable()
    import ebcage
    lazy = dict(ebcage._LAZY, library="library")
    rows = "".join(f"| [`ebcage.{n}`][ebcage.{m}.{n}] | [`ebcage.{m}`](api/{m.split('.')[0]}.md) |\n"
                   if n != "library" else f"| `ebcage.library` | [`ebcage.library`](api/library.md) |\n"
                   for n, m in lazy.items())
    return ("# Python API\n\n"
            "Written from the docstrings (NumPy style) when the site is built: one page per room of the "
            "package, every public module and every public name in it. The names below are the top "
            "level of `ebcage`, loaded on first use so that `import ebcage` stays fast.\n\n"
            "::: ebcage\n    options:\n      members: false\n      show_root_heading: false\n\n"
            "| name | defined in |\n|---|---|\n" + rows + "\n"
            "All errors of bad input are `ebcage.EbcageError` (a `ValueError`): `SceneError`, "
            "`GeometryError`, `ParameterError`; a failed soundness check raises `SoundnessError`.\n\n"
            "Rooms: " + ", ".join(f"[`{r}`](api/{r}.md)" for r in api_rooms()) + ".\n")


def api_room_markdown(room: str, modules: List[str]) -> str:
    """A room's page: its own module's heading is the page's title, its submodules' are sections."""
    return "\n".join(f"::: {mod}\n    options:\n      heading_level: {1 if i == 0 else 2}\n"
                     for i, mod in enumerate(modules))


# --- the architecture drawing ---------------------------------------------------------------

def contract() -> Dict[str, Any]:
    """The rooms contract of pyproject.toml: its layers contract over the whole package (the
    others order the modules inside one room, ``containers``).
    """
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib  # type: ignore[no-redef]
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contracts = [c for c in data["tool"]["importlinter"]["contracts"]
                 if c["type"] == "layers" and "containers" not in c]
    assert len(contracts) == 1, "pyproject.toml has one layers contract over the whole package"
    return contracts[0]


def layers() -> List[Tuple[List[str], bool]]:
    """The contract's layers, top to bottom: (the rooms of the layer, whether they are independent:
    ``a | b`` may not import each other, ``a : b`` may)."""
    out = []
    for layer in contract()["layers"]:
        independent = "|" in layer
        names = [n.strip().strip("()").strip() for n in re.split(r"[|:]", layer)]
        out.append(([n.removeprefix("ebcage.") for n in names], independent))
    return out


def architecture_svg() -> str:
    rows = layers()
    box_h, gap, width, left = 30, 16, 760, 40
    height = len(rows) * (box_h + gap) + 20
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="13">',
             '<title>The rooms of ebcage: a module imports only from the rooms below it</title>',
             '<defs><marker id="a" viewBox="0 0 10 10" refX="5" refY="5" markerWidth="6" markerHeight="6" '
             'orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#555"/></marker></defs>',
             f'<line x1="18" y1="14" x2="18" y2="{height - 14}" stroke="#555" stroke-width="2" marker-end="url(#a)"/>',
             f'<text x="12" y="{height / 2}" transform="rotate(-90 12 {height / 2})" text-anchor="middle" '
             'fill="#555">imports go down</text>']
    for i, (names, independent) in enumerate(rows):
        y = 10 + i * (box_h + gap)
        span = (width - left - 10) / len(names)
        for j, name in enumerate(names):
            x = left + j * span
            parts.append(f'<rect x="{x + 2:.1f}" y="{y}" width="{span - 4:.1f}" height="{box_h}" rx="5" '
                         f'fill="#e8eaf6" stroke="#3f51b5"/>')
            parts.append(f'<text x="{x + span / 2:.1f}" y="{y + 20}" text-anchor="middle">{html.escape(name)}</text>')
            if j and independent:
                parts.append(f'<text x="{x:.1f}" y="{y + 20}" text-anchor="middle" fill="#c62828" '
                             'font-weight="bold">|</text>')
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


# --- the hooks ------------------------------------------------------------------------------

def guide_pages() -> List[str]:
    return sorted(p.relative_to(DOCS).as_posix() for p in (DOCS / "guide").glob("*.md"))


def _nav_files(nav: Any) -> List[str]:
    if isinstance(nav, str):
        return [nav]
    if isinstance(nav, list):
        return [f for item in nav for f in _nav_files(item)]
    if isinstance(nav, dict):
        return [f for v in nav.values() for f in _nav_files(v)]
    return []


def _title(page: Path) -> str:
    m = re.search(r"^#\s+(.+?)\s*$", page.read_text(encoding="utf-8"), re.M)
    return m.group(1) if m else page.stem.replace("-", " ").capitalize()


def _section(nav: List[Any], name: str) -> List[Any]:
    for item in nav:
        if isinstance(item, dict) and name in item:
            return item[name]
        if isinstance(item, dict):
            for v in item.values():
                if isinstance(v, list):
                    found = _section(v, name)
                    if found is not None:
                        return found
    return None  # type: ignore[return-value]


def on_config(config: Any) -> Any:
    nav = config["nav"]
    placed = set(_nav_files(nav))
    guides = _section(nav, "Guides")
    guides.extend({_title(DOCS / p): p} for p in guide_pages() if p not in placed)
    if not guides:  # no guide page yet: no empty section
        nav[:] = [item for item in nav if not (isinstance(item, dict) and "Guides" in item)]
    api = _section(nav, "Python API")
    api.append({"Overview": "reference/api.md"})
    api.extend({f"ebcage.{room}": f"reference/api/{room}.md"} for room in api_rooms())
    return config


def generated_files() -> Dict[str, str]:
    """Every file the build writes from the code: path inside docs/ -> its text."""
    generated = {"reference/cli.md": cli_markdown(), "reference/api.md": api_index_markdown(),
                 "images/architecture.svg": architecture_svg()}
    if (ROOT / "CHANGELOG.md").exists():  # the repository's changelog, as a page
        generated["changelog.md"] = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    # the JSON Schemas that the file-formats page links to, copied from the package's data
    generated.update({f"reference/schemas/{f.name}": f.read_text(encoding="utf-8")
                      for f in sorted((PACKAGE / "data" / "schemas").glob("*.json"))})
    generated.update({f"reference/api/{room}.md": api_room_markdown(room, mods) for room, mods in api_rooms().items()})
    return generated


def on_files(files: Any, config: Any) -> Any:
    from mkdocs.structure.files import File
    for path, content in generated_files().items():
        files.append(File.generated(config, path, content=content))
    return files
