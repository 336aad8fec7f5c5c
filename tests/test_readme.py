"""The contract of the README and of every page of the docs site (docs/**/*.md): every shell
command and Python snippet in them runs, every link between them resolves (pages, headings,
images), and the command-line page names every command of the parser.

The blocks of one file run in its order in one shared temporary directory (a snippet may read a
file an earlier command of the same page wrote; each page starts afresh), with the virtual
environment's ``bin`` first on ``PATH``, as a user who ran ``source .venv/bin/activate`` would.
A shell line ending in ``# exits N`` must exit with status N; any other line must exit 0.  A
fenced block whose first line is ``# NAME.EXT: ...`` (the batch file) is written to NAME.EXT
before the blocks after it run.

Several pages show the same command on the same files (the cup's synthesis opens four of them):
a command or block that already ran in the session on the same inputs is not run again, its exit
status and the files it wrote are taken from that run (see :class:`Runs`).  Its inputs are its
text and every file of the directory but the figures and pages it does not name (no command
reads a figure it does not name); the runs are deterministic (seeded, counts not clocks).
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import json
import os
import re
import resource
import shlex
import shutil
import subprocess
import sys
import time
import unicodedata
from pathlib import Path
from typing import Callable, Dict, Iterator, List, Optional, Tuple

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
#: The files whose blocks run: the README and the site's pages (those the site build writes from the
#: code, the command-line and API references, hold no runnable blocks).
PAGES = [README] + sorted(DOCS.rglob("*.md"))
COMMAND_LINE_PAGE = DOCS / "getting-started.md"
BIN = Path(sys.executable).parent

#: Shell lines that are not run, by the start of the command, with the reason.  Keep it short.
EXEMPT: Dict[str, str] = {
    "make demo": "installs the Debian packages and the venv (the set-up itself)",
    "make test": "runs this test suite",
    "make bench": "the benchmarks take minutes (`make bench` is exercised by the lead)",
    ".venv/bin/python -m benchmarks.": "benchmarks take minutes; tests/test_bench_compare.py covers the checks",
    "dask scheduler": "starts a cluster on another machine's address (10.0.0.1)",
    "dask worker": "needs the scheduler above",
    "ebcage batch batch.yaml --out results/ --scheduler": "needs the scheduler above",
}

#: Python blocks that are not run, by a string they contain, with the reason.
EXEMPT_PYTHON: Dict[str, str] = {}

FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```\s*$", re.S | re.M)
EXITS = re.compile(r"#\s*exits\s+(\d+)\s*$")
FILE_HEADER = re.compile(r"^#\s*([\w.-]+\.(?:ya?ml|json)):")


def cpu_seconds() -> float:
    """CPU time of this process and its finished children (what a quiet machine's wall time tracks)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def name(page: Path) -> str:
    return page.relative_to(ROOT).as_posix()


def blocks(page: Path = README) -> List[Tuple[str, str, int]]:
    """The fenced blocks of a page: (language, text, line number of the fence)."""
    text = page.read_text(encoding="utf-8")
    return [(m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1) for m in FENCE.finditer(text)]


def shell_commands(block: str) -> List[Tuple[str, int]]:
    """The commands of a sh block, continuation lines joined, blank and comment lines dropped:
    (command, expected exit status)."""
    out: List[Tuple[str, int]] = []
    pending = ""
    for line in block.splitlines():
        if pending:
            line = pending + " " + line.strip()
            pending = ""
        if line.rstrip().endswith("\\"):
            pending = line.rstrip()[:-1].rstrip()
            continue
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        m = EXITS.search(stripped)
        status = int(m.group(1)) if m else 0
        out.append((stripped, status))
    assert not pending, f"a continuation line ends the block: {pending!r}"
    return out


def exemption(command: str) -> Optional[str]:
    return next((why for start, why in EXEMPT.items() if command.startswith(start)), None)


def github_slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, markup and punctuation dropped (hyphens and
    underscores kept), spaces to hyphens."""
    s = re.sub(r"`|\*\*|\*|\[|\]\([^)]*\)", "", heading.strip()).lower()
    s = "".join(ch for ch in s if ch in " -_" or unicodedata.category(ch)[0] in "LN")
    return s.replace(" ", "-")


def site_slug(heading: str) -> str:
    """The site's anchor of a heading (Python-Markdown's toc ``slugify``): markup dropped, accents
    folded, punctuation but hyphens and underscores dropped, lower case, spaces to hyphens."""
    s = re.sub(r"`|\*\*|\*|\[|\]\([^)]*\)", "", heading.strip())
    s = unicodedata.normalize("NFKD", s).encode("ascii", "ignore").decode("ascii")
    s = re.sub(r"[^\w\s-]", "", s).strip().lower()
    return re.sub(r"[-\s]+", "-", s)


def headings(page: Path = README) -> List[str]:
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    return [m.group(1) for m in re.finditer(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, re.M)]


def anchors(page: Path) -> set:
    slug = github_slug if page == README else site_slug
    return {slug(h) for h in headings(page)}


def section(title: str, page: Path = COMMAND_LINE_PAGE) -> str:
    """The text of a ``## title`` section, its subsections included."""
    text = page.read_text(encoding="utf-8")
    m = re.search(rf"^## {re.escape(title)}\s*$(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert m, f"{name(page)} has no section '## {title}'"
    return m.group(1)


def subcommands() -> Dict[str, str]:
    """The parser's commands, in ``ebcage --help`` order, with their one-line help."""
    from ebcage.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.__class__.__name__ == "_SubParsersAction")
    return {a.dest: a.help for a in sub._choices_actions}


TABLE_START = "<!-- command table: written by tests/test_readme.py from the parser (EBCAGE_UPDATE_DOCS=1) -->\n"
TABLE_END = "<!-- end of command table -->\n"


def command_table() -> str:
    rows = "".join(f"| `ebcage {name}` | {text} |\n" for name, text in subcommands().items())
    return "| command | what it does |\n|---|---|\n" + rows


def test_command_table_is_the_parsers() -> None:
    """The getting-started page's table of commands is generated from the parser;
    EBCAGE_UPDATE_DOCS=1 rewrites it."""
    text = COMMAND_LINE_PAGE.read_text(encoding="utf-8")
    i, j = text.index(TABLE_START) + len(TABLE_START), text.index(TABLE_END)
    if os.environ.get("EBCAGE_UPDATE_DOCS") == "1" and text[i:j] != command_table():
        COMMAND_LINE_PAGE.write_text(text[:i] + command_table() + text[j:], encoding="utf-8")
        text = COMMAND_LINE_PAGE.read_text(encoding="utf-8")
        j = text.index(TABLE_END)
    assert text[i:j] == command_table(), "run EBCAGE_UPDATE_DOCS=1 pytest tests/test_readme.py -k table"


def test_slugs_follow_github_rules() -> None:
    assert github_slug("What the numbers mean") == "what-the-numbers-mean"
    assert github_slug("Bring your own part and gripper") == "bring-your-own-part-and-gripper"
    assert github_slug("`ebcage.batch` and the `results/` folder!") == "ebcagebatch-and-the-results-folder"
    assert github_slug("Errors, limits & exit codes") == "errors-limits--exit-codes"


def test_shell_lines_are_parsed_as_a_user_types_them() -> None:
    cmds = shell_commands("# a comment\nebcage a \\\n    --b 1  # note\n\nebcage c  # exits 2\n")
    assert cmds == [("ebcage a --b 1  # note", 0), ("ebcage c  # exits 2", 2)]


def test_slugs_follow_the_sites_rules() -> None:
    assert site_slug("9. Exact slices") == "9-exact-slices"
    assert site_slug("`ebcage synth`'s options!") == "ebcage-synths-options"
    assert site_slug("Errors, limits & exit codes") == "errors-limits-exit-codes"


@functools.lru_cache(maxsize=None)
def generated() -> set:
    """Paths (inside docs/) that the site build writes from the code (scripts/docs_hooks.py)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "scripts" / "docs_hooks.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)  # type: ignore[union-attr]
    return set(hooks.generated_files())


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def dead_links(page: Path) -> List[str]:
    """The relative links of a page that reach no file (the README: the repository's; a docs page:
    the site's, those the build writes included) or no heading of their page; images included."""
    made = generated()
    dead = []
    for link in LINK.findall(FENCE.sub("", page.read_text(encoding="utf-8"))):
        if re.match(r"[a-z]+:", link):
            continue
        path, _, anchor = link.partition("#")
        target = (page.parent / path).resolve() if path else page
        inside_docs = target.is_relative_to(DOCS)
        if not target.exists() and not (inside_docs and target.relative_to(DOCS).as_posix() in made):
            dead.append(link)
        elif anchor and target.exists() and target.suffix == ".md" and anchor not in anchors(target):
            dead.append(link)
    return dead


@pytest.mark.parametrize("page", PAGES, ids=name)
def test_links_resolve(page: Path) -> None:
    dead = dead_links(page)
    assert not dead, f"{name(page)}: links that reach nothing: {dead}"


def test_link_check_finds_dead_links(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text("# Title\n[a](#title) [b](#nothing) [c](missing.md) ![d](gone.png) [e](https://x.org)\n")
    assert dead_links(page) == ["#nothing", "missing.md", "gone.png"]
    links = [link for p in PAGES for link in LINK.findall(p.read_text(encoding="utf-8"))]
    assert sum("#" in link for link in links) > 5, "the pages link to headings; the pattern must find them"


def test_command_line_section_names_every_command() -> None:
    names = list(subcommands())
    assert len(names) >= 10
    tour = section("The command line")
    missing = [n for n in names if not re.search(rf"ebcage {re.escape(n)}\b", tour)]
    assert not missing, f"{name(COMMAND_LINE_PAGE)}'s command-line section does not show: {missing}"


def test_readme_says_how_to_run_the_tool() -> None:
    text = README.read_text(encoding="utf-8")
    assert "source .venv/bin/activate" in text and ".venv/bin/ebcage" in text


def test_readme_stays_short() -> None:
    """The README is what a visitor needs; the rest lives in the docs site."""
    assert len(README.read_text(encoding="utf-8").splitlines()) <= 200


def test_exemptions_are_still_in_the_pages() -> None:
    """An exemption whose command left every page is dead weight: drop it."""
    cmds = [c for p in PAGES for lang, b, _ in blocks(p) if lang == "sh" for c, _ in shell_commands(b)]
    unused = [start for start in EXEMPT if not any(c.startswith(start) for c in cmds)]
    assert not unused, f"exemptions that match no command of the pages: {unused}"
    pythons = [b for p in PAGES for lang, b, _ in blocks(p) if lang == "python"]
    unused = [s for s in EXEMPT_PYTHON if not any(s in b for b in pythons)]
    assert not unused, f"python exemptions that match no block of the pages: {unused}"


def test_batch_file_in_readme_is_valid(tmp_path: Path) -> None:
    """The batch file is not run (see EXEMPT) but must load, and give the jobs its comment counts."""
    from ebcage.batch.spec import load_spec
    files = [(FILE_HEADER.match(b), b) for p in PAGES for lang, b, _ in blocks(p) if lang in ("yaml", "yml")]
    files = [(m.group(1), b) for m, b in files if m]
    assert files, "the pages show a batch file"
    for name, text in files:
        (tmp_path / name).write_text(text, encoding="utf-8")
        jobs = load_spec(tmp_path / name).jobs()
        said = re.search(r"=\s*(\d+)\s+jobs", text.splitlines()[0])
        if said:
            assert len(jobs) == int(said.group(1)), f"{name} says {said.group(1)} jobs, gives {len(jobs)}"


def test_help_texts_cite_no_private_notes() -> None:
    from ebcage.cli import build_parser
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        assert not re.search(r"\bnotes\b", p.format_help()), f"ebcage {name} --help cites the notes"


def runnable(page: Path) -> List[str]:
    """The shell commands and Python blocks of a page that are run (not exempt)."""
    out = []
    for lang, text, _ in blocks(page):
        if lang == "sh":
            out += [c for c, _ in shell_commands(text) if not exemption(c)]
        elif lang == "python" and not any(s in text for s in EXEMPT_PYTHON):
            out.append(text)
    return out


def test_the_pages_blocks_are_found() -> None:
    counts = {name(p): len(runnable(p)) for p in PAGES}
    assert sum(counts.values()) >= 40, counts
    assert counts["README.md"] >= 3 and counts["docs/getting-started.md"] >= 10, counts


#: Files no command reads unless it names them: figures, animations and HTML pages.
UNREAD_SUFFIXES = (".png", ".gif", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".mp4",
                   ".html", ".htm")


def _files(folder: Path) -> Dict[str, Tuple[int, int]]:
    """Every file under ``folder``: relative path -> (size, modification time in ns)."""
    out = {}
    for f in sorted(folder.rglob("*")):
        if f.is_file():
            st = f.stat()
            out[f.relative_to(folder).as_posix()] = (st.st_size, st.st_mtime_ns)
    return out


class Runs:
    """The commands and blocks the pages ran in this session (shared by the xdist workers of the
    session through a folder, one lock per run): a run is known by its text and its inputs, the
    contents of the directory's files but the figures and pages its text does not name; what is
    kept is its outcome (an exit status, or a Python block's error) and the files it wrote."""

    def __init__(self, folder: Path):
        self.folder = folder
        folder.mkdir(parents=True, exist_ok=True)

    @staticmethod
    def key(text: str, cwd: Path, shell: bool = False) -> str:
        if shell:  # a command's words: its comment (which differs between the pages) dropped
            with contextlib.suppress(ValueError):
                text = "\0".join(shlex.split(text, comments=True))
        h = hashlib.sha256(text.encode())
        for rel in _files(cwd):
            if rel.lower().endswith(UNREAD_SUFFIXES) and Path(rel).name not in text:
                continue
            h.update(b"\0" + rel.encode() + b"\0" + hashlib.sha256((cwd / rel).read_bytes()).digest())
        return h.hexdigest()[:32]

    @contextlib.contextmanager
    def _locked(self, key: str) -> Iterator[None]:
        with open(self.folder / f"{key}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # another worker running the same command: wait for it
            try:
                yield
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)

    def run(self, text: str, cwd: Path, execute: Callable[[], object], shell: bool = False) -> Tuple[object, bool]:
        """``execute()``'s outcome (JSON-able), run in ``cwd`` unless it ran on the same inputs before
        (then its files are copied into ``cwd``); and whether it was run now.  ``shell``: ``text``
        is a shell command, known by its words."""
        key = self.key(text, cwd, shell)
        done = self.folder / key
        with self._locked(key):
            if not done.is_dir():
                before = _files(cwd)
                outcome = execute()
                after = _files(cwd)
                staging = self.folder / f"{key}.partial"
                shutil.rmtree(staging, ignore_errors=True)
                for rel, stamp in after.items():
                    if before.get(rel) != stamp:
                        (staging / "files" / rel).parent.mkdir(parents=True, exist_ok=True)
                        shutil.copy2(cwd / rel, staging / "files" / rel)
                staging.mkdir(exist_ok=True)
                (staging / "outcome.json").write_text(json.dumps(
                    {"outcome": outcome, "deleted": sorted(set(before) - set(after))}))
                staging.rename(done)
                return outcome, True
        kept = json.loads((done / "outcome.json").read_text())
        for rel in kept["deleted"]:
            (cwd / rel).unlink(missing_ok=True)
        if (done / "files").is_dir():
            shutil.copytree(done / "files", cwd, dirs_exist_ok=True)
        return kept["outcome"], False


@pytest.fixture(scope="session")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Runs:
    base = tmp_path_factory.getbasetemp()
    # the workers of one xdist session share their base's parent (a later session has another)
    return Runs((base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "doc-runs")


def test_a_run_is_taken_again_only_on_the_same_inputs(tmp_path: Path) -> None:
    runs, calls = Runs(tmp_path / "runs"), []
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        d.mkdir()
        (d / "in.json").write_text("1")

    def write_out(d: Path) -> Callable[[], object]:
        def execute() -> object:
            calls.append(d)
            (d / "out.json").write_text(f"from {d.name}")
            (d / "fig.png").write_text("figure")
            return 0
        return execute
    assert runs.run("make out", a, write_out(a)) == (0, True)
    (b / "other.png").write_text("a figure the command does not name")
    assert runs.run("make out", b, write_out(b)) == (0, False)  # the same inputs: a's files copied
    assert (b / "out.json").read_text() == "from a" and (b / "fig.png").exists() and calls == [a]
    (b / "in.json").write_text("2")  # another input: run again
    assert runs.run("make out", b, write_out(b)) == (0, True) and (b / "out.json").read_text() == "from b"
    assert runs.run("make out other.png", b, write_out(b))[1]  # a figure it names is an input
    assert runs.key("ebcage x 'a b'  # one page", a, shell=True) == runs.key("ebcage x 'a b' # another", a, shell=True)
    assert runs.key("ebcage x 'a b'", a, shell=True) != runs.key("ebcage x a b", a, shell=True)


@pytest.fixture(scope="session")
def ebcage_bin() -> Iterator[Optional[Path]]:
    """The folder of the ``ebcage`` the pages' shell lines call: tests/_doc_runner.py's client of a
    server that imported ebcage once and forks a process per command (None: the real one, with
    ``EBCAGE_DOCS_FORK=0``).  Its folder also holds the server's socket."""
    if os.environ.get("EBCAGE_DOCS_FORK") == "0":
        yield None
        return
    import tempfile

    import _doc_runner
    folder = Path(tempfile.mkdtemp(prefix="ebcage-docs-"))  # short: a socket's path has at most 107 bytes
    sock = folder / "server.sock"
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("PYTHONPATH", None)
    server = subprocess.Popen([sys.executable, str(Path(__file__).with_name("_doc_runner.py")), str(sock)],
                              env=env, stdin=subprocess.DEVNULL)
    try:
        for _ in range(1200):  # it imports numpy, matplotlib and ebcage first
            if sock.exists() or server.poll() is not None:
                break
            time.sleep(0.05)
        assert sock.exists(), f"the docs' command server did not start (exit status {server.poll()})"
        _doc_runner.install(folder)
        yield folder
    finally:
        server.kill()
        server.wait()
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize("page", PAGES, ids=name)
def test_every_command_and_snippet_runs(page: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        runs: Runs, ebcage_bin: Optional[Path]) -> None:
    first = f"{ebcage_bin}{os.pathsep}" if ebcage_bin else ""
    env = dict(os.environ, PATH=f"{first}{BIN}{os.pathsep}{os.environ.get('PATH', '')}", MPLBACKEND="Agg")
    env.pop("PYTHONPATH", None)
    forked_cpu = tmp_path.parent / f"{tmp_path.name}-forked-cpu.txt"  # CPU seconds of the forked commands
    if ebcage_bin:
        env.update(EBCAGE_DOCS_SERVER=str(ebcage_bin / "server.sock"), EBCAGE_DOCS_CPU_LOG=str(forked_cpu))

    def forked() -> float:
        return sum(map(float, forked_cpu.read_text().split())) if forked_cpu.exists() else 0.0
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    failures: List[str] = []
    timings: List[Tuple[float, float, str]] = []
    ran = 0
    where = name(page)
    for lang, text, line in blocks(page):
        header = FILE_HEADER.match(text)
        if header and lang in ("yaml", "yml", "json"):
            (tmp_path / header.group(1)).write_text(text, encoding="utf-8")
        elif lang == "sh":
            for cmd, status in shell_commands(text):
                if exemption(cmd):
                    continue
                t0, c0 = time.perf_counter(), cpu_seconds() + forked()

                def execute(cmd: str = cmd) -> object:
                    p = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, env=env, capture_output=True,
                                       text=True, stdin=subprocess.DEVNULL, timeout=600)
                    return [p.returncode, p.stderr[-1500:]]
                outcome, now = runs.run(cmd, tmp_path, execute, shell=True)
                code, err = outcome  # type: ignore[misc]
                timings.append((time.perf_counter() - t0, cpu_seconds() + forked() - c0,
                                cmd if now else f"(ran before) {cmd}"))
                ran += 1
                if code != status:
                    failures.append(f"{where} line {line}: `{cmd}` exited {code}, not {status}:\n{err}")
        elif lang == "python":
            if any(s in text for s in EXEMPT_PYTHON):
                continue
            t0, c0 = time.perf_counter(), cpu_seconds()

            def execute(text: str = text, line: int = line) -> object:
                try:
                    exec(compile(text, f"{where}:{line}", "exec"), {"__name__": "__readme__"})
                except Exception as e:  # noqa: BLE001 - every failure is reported with its block
                    return f"{type(e).__name__}: {e}"
                return None
            error, now = runs.run(text, tmp_path, execute)
            if error is not None:
                failures.append(f"{where} line {line}: python block raised {error}")
            timings.append((time.perf_counter() - t0, cpu_seconds() - c0,
                            f"python block at line {line}" + ("" if now else " (ran before)")))
            ran += 1
    print(f"{where}: {len(timings)} commands and blocks, {sum(w for w, _, _ in timings):.1f} s wall, "
          f"{sum(c for _, c, _ in timings):.1f} s CPU; the longest (wall, CPU):")
    for wall, cpu, what in sorted(timings, key=lambda r: -r[1])[:10]:
        print(f"{wall:7.2f} s {cpu:7.2f} s  {what[:110]}")
    assert ran == len(runnable(page)), f"{where}: {ran} blocks and commands ran, not {len(runnable(page))}"
    assert not failures, "\n\n".join(failures)


@pytest.mark.slow
def test_bounds_quoted_in_the_docs_are_the_examples() -> None:
    """The numbers of the bounds page for the cup's resting pose (and docs/bounds.png, written by
    ``python -m ebcage.examples.bounds``) are what that example computes."""
    import numpy as np

    import ebcage
    m = re.search(r"resting pose \(exact u\* = [\d.]+ J\): lower ([\d.]+) J, upper ([\d.]+) J",
                  (DOCS / "how-to" / "bounds-of-one-pose.md").read_text())
    assert m, "the bounds page quotes the bounds of the cup's resting pose"
    a = ebcage.analyze(ebcage.library.scenes.load("cup"), (0.0, 0.05 * np.cos(np.pi / 32), 0.0),
                       samples=200_000, seed=0)
    assert f"{a.lower:.4f}" == m.group(1)
    assert a.upper is not None and f"{a.upper:.4f}" == m.group(2)
