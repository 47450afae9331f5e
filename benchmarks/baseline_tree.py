"""The solver before issue 12 (commit ``BASELINE_COMMIT``, numpy only), checked out as a git worktree:
where the solver bench and scripts/reference_reproducibility.py run the previous implementation from."""
from __future__ import annotations

import subprocess
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE_COMMIT = "d34ceb3"


@contextmanager
def baseline_worktree(parent: Path, commit: str = BASELINE_COMMIT):
    """Yield ``parent/baseline``, a detached worktree of ``commit``; removed (and pruned) on exit."""
    tree = Path(parent) / "baseline"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), commit],
                   check=True, capture_output=True)
    try:
        yield tree
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], capture_output=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], capture_output=True)
