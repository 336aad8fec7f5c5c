#!/usr/bin/env bash
# Installs what ebcage needs, idempotently and quietly when everything is present:
# Debian packages (CGAL, GMP, MPFR, Boost, TBB, a C++ compiler), a virtual environment in
# .venv, and the package itself built from this checkout.  Usage: scripts/bootstrap.sh [test|bench]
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
reqs="scikit-build-core>=0.10 nanobind>=2.0 numpy>=1.22 shapely>=2.0 matplotlib>=3.5 pymunk>=7 cmake>=3.18 ninja"
# the optional features (pyproject's extras): import, batch, optimize, report, planning
optional="trimesh>=4 rtree scipy networkx manifold3d ezdxf>=1.1 svgelements>=1.9 yourdfpy>=0.0.56 distributed>=2024.1 dask-jobqueue>=0.8 pyyaml>=6 pyarrow>=14 pandas>=2 optuna>=3.5 plotly>=5.18 jinja2>=3.1 ompl>=1.7 imageio-ffmpeg>=0.4"
case "$extras" in
  test) reqs="$reqs $optional pytest>=7 pytest-timeout gudhi>=3.8 hypothesis>=6 selenium>=4.10 jsonschema>=4 ruff>=0.5 import-linter>=2" ;;
  bench) reqs="$reqs $optional gudhi>=3.8" ;;
esac
stamp_deps="$VENV/.ebcage-deps-$(echo "$reqs" | cksum | cut -d' ' -f1)"
if [ ! -f "$stamp_deps" ]; then
  say "installing Python packages"
  pip_q $reqs
  touch "$stamp_deps"
fi

# --- build and install the package (again only when the C++ core, the build or the file set changed)
# An editable install: Python files are used from src/ as they are, the extension is rebuilt
# (incrementally, in build/) only when a C++ or build file changes.  The install maps the
# package's files by name, so adding or removing a module also reinstalls (in seconds).
hash=$( (cat pyproject.toml CMakeLists.txt; find src/core -type f -print0 | sort -z | xargs -0 cat;
         find src/ebcage -type f ! -name '*.pyc' ! -name '*.so' | sort) | cksum | cut -d' ' -f1)
stamp="$VENV/.ebcage-build"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$hash" ] || ! "$VENV/bin/python" -c 'import ebcage._core' >/dev/null 2>&1; then
  say "building ebcage (C++ core, a minute on 2 cores)"
  CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-2}" pip_q --no-build-isolation --no-deps -e .
  echo "$hash" > "$stamp"
fi
