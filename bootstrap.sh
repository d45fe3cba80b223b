#!/usr/bin/env bash
# Sets up the project in ./.venv (idempotent) and runs one job:
#   bash bootstrap.sh compare-models [ARGS...]   -> python -m cosim compare-models ARGS
#   bash bootstrap.sh test [PYTEST ARGS...]      -> the whole test suite, a worker a core
#   bash bootstrap.sh cosim ARGS...              -> python -m cosim ARGS
# Needs only python3 (>= 3.11) and a C compiler.
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
stamp=.venv/.installed-$(sha1sum pyproject.toml | cut -c1-12)
if [ ! -f "$stamp" ]; then
    # the install log is shown only when the install fails
    if ! { .venv/bin/python -m pip install --upgrade pip &&
           .venv/bin/python -m pip install -e ".[test]"; } > .venv/install.log 2>&1; then
        cat .venv/install.log >&2
        echo "bootstrap.sh: installing the project failed (log above)" >&2
        exit 1
    fi
    rm -f .venv/.installed-*
    touch "$stamp"
fi
job=${1:-test}
shift || true
case "$job" in
    # one pytest worker a core (pytest-xdist); the tests that read the one suite run
    # share a worker (tests/conftest.py)
    test) exec .venv/bin/python -m pytest -q -n auto --dist loadgroup "$@" ;;
    compare-models) exec .venv/bin/python -m cosim compare-models "$@" ;;
    cosim) exec .venv/bin/python -m cosim "$@" ;;
    *) echo "bootstrap.sh: unknown job '$job' (expected test, compare-models or cosim)" >&2; exit 2 ;;
esac
