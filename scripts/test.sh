#!/usr/bin/env bash
# The README's test command: installs what the tests need (tox, pinned) and runs
# the whole tox matrix on both cores.  Prints the wall time at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
python3 -m pip install -q -c constraints.txt tox tox-uv
# tox-uv installs with uv, which does not read pip's configuration: hand it pip's find-links (where
# this machine keeps the CPU build of torch; without it the torch pin resolves to the CUDA build).
if [ -z "${UV_FIND_LINKS:-}" ]; then
  links="${PIP_FIND_LINKS:-$(python3 -m pip config get global.find-links 2>/dev/null || true)}"
  [ -n "$links" ] && export UV_FIND_LINKS="$links"
fi
# Each tox environment removes itself once its commands are done (scripts/tox_prune.py):
# the peak disk use is the two environments running at once, not all eight.
# HFPC_TOX_PRUNE=0 keeps them for local re-runs.
export HFPC_TOX_PRUNE="${HFPC_TOX_PRUNE:-1}"
status=0
python3 -m tox -p 2 --parallel-live "$@" || status=$?
df -h . | tail -1 | awk '{print "disk free after the matrix: " $4}'
echo "test matrix finished in $(( $(date +%s) - start )) s"
exit $status
