import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args, cwd=None, env=None, timeout=600):
    """Run the installed ``rsm`` console script; returns CompletedProcess (text)."""
    exe = Path(sys.executable).with_name("rsm")
    old = os.environ.get("PYTHONPATH", "")      # this checkout's rsm, not the editable install's
    full_env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT)] + ([old] if old else [])), **(env or {})}
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, cwd=cwd, env=full_env,
                          timeout=timeout)


@pytest.fixture
def rsm_cli():
    return run_cli


def numpy_baseline_env() -> dict:
    """The environment of a Python that uses numpy's baseline kernels only (none of its dispatched
    SIMD): on a CPU with AVX-512 it stands in for one without."""
    from numpy._core._multiarray_umath import __cpu_dispatch__
    return {**os.environ, "NPY_DISABLE_CPU_FEATURES": " ".join(__cpu_dispatch__)}
