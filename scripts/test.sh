#!/usr/bin/env bash
# The README's test command: installs what the tests need (tox, pinned) and runs
# the whole tox matrix on both cores.  Prints the wall time at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
python3 -m pip install -q -c constraints.txt tox
status=0
python3 -m tox -p 2 --parallel-live "$@" || status=$?
echo "test matrix finished in $(( $(date +%s) - start )) s"
exit $status
