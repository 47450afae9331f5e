"""The solver before issue 12 (commit ``BASELINE_COMMIT``, numpy only), checked out as a git worktree:
where the solver bench, scripts/make_solver_reference.py and scripts/reference_reproducibility.py run the previous implementation from."""
from __future__ import annotations

import platform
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


def machine_description() -> str:
    """CPU model, numpy version with the widest vector unit its SIMD dispatch uses, Python version."""
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy as np
    from numpy._core._multiarray_umath import __cpu_features__ as features  # numpy's SIMD dispatch
    vector = next((f for f in ("AVX512F", "AVX2", "AVX", "SSE42") if features.get(f)), "unknown")
    return (f"{model or platform.processor() or platform.machine()}, numpy {np.__version__} "
            f"(widest vector unit {vector}), Python {platform.python_version()}")
