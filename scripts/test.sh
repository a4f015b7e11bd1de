#!/usr/bin/env bash
# Lint and run the default test suite (slow sweeps are skipped: pass -m slow to run them).
# Tests run in TEST_WORKERS pytest-xdist processes (default 2), one test file per worker at a time,
# so a file's module fixtures are built once. Most test time is console-script start-up, which is
# single-threaded; TEST_WORKERS=0 runs them in this process, one after the other.
source "$(dirname "$0")/_venv.sh"
ruff check .
ruff format --check .
python -m pytest -n "${TEST_WORKERS:-2}" --dist loadfile "$@"
