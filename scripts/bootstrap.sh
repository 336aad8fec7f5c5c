#!/usr/bin/env bash
# Installs what ebcage needs, idempotently and quietly when everything is present:
# Debian packages (CGAL, GMP, MPFR, Boost, TBB, a C++ compiler), a virtual environment in
# .venv, and the package itself built from this checkout.  Usage: scripts/bootstrap.sh [EXTRA]
# (an extra of pyproject.toml: `all` for every optional feature, `test`, `bench`)
set -euo pipefail
cd "$(dirname "$0")/.."
extras="${1:-}"
VENV=.venv
PY="${PYTHON:-python3}"

say() { echo "bootstrap: $*" >&2; }

# --- system packages -----------------------------------------------------------------------
need=()
sys_pkgs="libcgal-dev libgmp-dev libmpfr-dev libboost-dev libtbb-dev g++ make"
# the browser tests of the HTML reports drive Debian's Chromium through its chromedriver
[ "$extras" = test ] && sys_pkgs="$sys_pkgs chromium chromium-driver"
for pkg in $sys_pkgs; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
done
if ! "$PY" -c 'import venv, ensurepip' >/dev/null 2>&1; then need+=(python3-venv); fi
if ! "$PY" -c 'import sysconfig, os, sys; sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))'; then
  need+=(python3-dev)
fi
if [ ${#need[@]} -gt 0 ]; then
  command -v apt-get >/dev/null || { say "missing ${need[*]} and no apt-get: install them by hand"; exit 1; }
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  say "installing ${need[*]} with apt-get"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

# --- virtual environment -------------------------------------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
  say "creating $VENV"
  "$PY" -m venv "$VENV"
fi
pip_q() { "$VENV/bin/python" -m pip install -q --disable-pip-version-check "$@"; }
# pyproject.toml is the one list of dependencies: its build requirements, its dependencies and
# the extra asked for (extras naming ebcage[...] expanded), read here, restated nowhere.
stamp_deps="$VENV/.ebcage-deps-${extras:-core}-$(cksum < pyproject.toml | cut -d' ' -f1)"
if [ ! -f "$stamp_deps" ]; then
  say "installing Python packages${extras:+ (with the extra $extras)}"
  "$VENV/bin/python" -c 'import tomllib' 2>/dev/null || pip_q tomli
  reqs=$("$VENV/bin/python" - "$extras" <<'PY'
import re, sys
try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib
with open("pyproject.toml", "rb") as f:
    meta = tomllib.load(f)
project, extras = meta["project"], meta["project"].get("optional-dependencies", {})
reqs, seen = list(meta["build-system"]["requires"]) + list(project.get("dependencies", [])), set()
todo = [sys.argv[1]] if sys.argv[1] else []
while todo:
    extra = todo.pop()
    if extra in seen:
        continue
    if extra not in extras:
        sys.exit(f"bootstrap: pyproject.toml has no extra {extra!r} (it has {', '.join(extras)})")
    seen.add(extra)
    for req in extras[extra]:
        own = re.fullmatch(re.escape(project["name"]) + r"\s*\[([^\]]*)\]", req.strip())
        todo += [e.strip() for e in own.group(1).split(",")] if own else []
        reqs += [] if own else [req]
print("\n".join(dict.fromkeys(reqs)))
PY
  )
  mapfile -t reqs <<< "$reqs"
  pip_q "${reqs[@]}"
  # and what the build backend itself asks for (cmake and ninja, unless the system has them)
  build_reqs=$("$VENV/bin/python" -c \
    'from scikit_build_core.build import get_requires_for_build_editable as r; print(" ".join(r()))')
  [ -z "$build_reqs" ] || pip_q $build_reqs
  rm -f "$VENV/.ebcage-deps-${extras:-core}-"*
  touch "$stamp_deps"
fi

# --- build and install the package (again only when the C++ core, the build, the version or the file set
# changed)
# An editable install: Python files are used from src/ as they are, the extension is rebuilt
# (incrementally, in build/) only when a C++ or build file changes.  The install maps the
# package's files by name, so adding or removing a module also reinstalls (in seconds).
hash=$( (cat pyproject.toml CMakeLists.txt src/ebcage/_version.py; find src/core -type f -print0 | sort -z | xargs -0 cat;
         find src/ebcage -type f ! -name '*.pyc' ! -name '*.so' | sort) | cksum | cut -d' ' -f1)
stamp="$VENV/.ebcage-build"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$hash" ] || ! "$VENV/bin/python" -c 'import ebcage._core' >/dev/null 2>&1; then
  say "building ebcage (C++ core, a minute on 2 cores)"
  CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-2}" pip_q --no-build-isolation --no-deps -e .
  echo "$hash" > "$stamp"
fi
