"""Delete the tox environment this interpreter runs in, once its commands are done.

Used as the last ``commands_post`` of every tox environment.  It does nothing
unless ``HFPC_TOX_PRUNE=1`` (``scripts/test.sh`` sets it).  Each environment
holds its own copy of torch, Pinocchio and llvmlite, about 2 GB, and seven of
them do not fit on every CI disk; pruning keeps the peak at the two
environments that ``tox -p 2`` runs at once.  tox runs ``commands_post`` even
when the commands failed, so a failing environment is pruned too; its exit
code is still the one tox reports.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path


def main() -> int:
    if os.environ.get("HFPC_TOX_PRUNE") != "1":
        return 0
    env_dir = Path(sys.prefix).resolve()
    tox_dir = env_dir.parent
    # Refuse anything that is not a virtual environment directly under a .tox dir.
    if sys.prefix == sys.base_prefix or tox_dir.name != ".tox":
        print(f"tox_prune: {env_dir} is not a tox environment; left alone", file=sys.stderr)
        return 0
    before = sum(f.stat().st_size for f in env_dir.rglob("*") if f.is_file() and not f.is_symlink())
    shutil.rmtree(env_dir, ignore_errors=True)
    print(f"tox_prune: removed {env_dir} ({before / 2**30:.2f} GiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
