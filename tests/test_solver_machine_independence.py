"""A run gives the same numbers on every x86-64 machine, whatever BLAS kernels it has.

numpy's OpenBLAS picks its kernels by CPU, and a 3x3 product or a LAPACK QR through them differs
in the last bit from one kernel to the next, which can flip a Newton decision (Table 6 run 33 at
default: 721 Newton iterations with the Zen kernels, 722 with SkylakeX's, before solver.exact).
OPENBLAS_CORETYPE=Nehalem (SSE only: it runs on any x86-64) stands in for another machine here.
numpy also picks its own SIMD kernels by CPU (on AVX-512 its float64 exp/log differ from the C
library's in the last bit); NPY_DISABLE_CPU_FEATURES with every target numpy dispatches to makes
it use its baseline kernels, which stands in for a CPU without them (on an AVX-512 machine this
compares AVX-512 against baseline, here AVX2 against baseline).
"""
import json
import os
import platform
import subprocess
import sys

import numpy as np
import pytest

from solver import LoadCase, load_params, simulate

CASES = [((75.0, 5.0, 1.57), {}, "default"),                      # Table 6 run 33: the sensitive one
         ((60.0, 3.0, 2.115), {"fruit_tilt_free": 0.0, "grip_slip_torque_Nmm": 100.0, "fruit_mass_kg": 0.29}, "coarse")]

_SCRIPT = """
import json, sys
from solver import LoadCase, load_params, simulate
out = []
for case, overrides, fidelity in json.loads(sys.argv[1]):
    r = simulate(LoadCase(*case), load_params(overrides), fidelity)
    out.append([r.force_N, r.time_s, r.info["newton_iterations"], r.energies_Nmm])
print(json.dumps(out))
"""


def _numbers(case, overrides, fidelity):
    r = simulate(LoadCase(*case), load_params(overrides), fidelity)
    return [r.force_N, r.time_s, r.info["newton_iterations"], r.energies_Nmm]


def _openblas_dynamic() -> bool:
    try:
        config = np.show_config(mode="dicts")
    except TypeError:   # numpy < 1.25
        return False
    blas = config.get("Build Dependencies", {}).get("blas", {})
    return "openblas" in str(blas.get("name", "")).lower() and "DYNAMIC_ARCH" in str(blas.get("openblas configuration", ""))


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64") or not _openblas_dynamic(),
                    reason="needs numpy's OpenBLAS with run-time kernel choice on x86-64")
def test_a_run_gives_the_same_numbers_with_other_blas_kernels():
    env = {**os.environ, "OPENBLAS_CORETYPE": "Nehalem"}
    proc = subprocess.run([sys.executable, "-c", _SCRIPT, json.dumps(CASES)], env=env, capture_output=True,
                          text=True, timeout=300, check=True)
    other = json.loads(proc.stdout.strip().splitlines()[-1])
    here = [json.loads(json.dumps(_numbers(*c))) for c in CASES]
    assert other == here


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"), reason="numpy's x86-64 dispatch")
def test_a_run_gives_the_same_numbers_without_numpys_simd_kernels():
    from conftest import numpy_baseline_env

    proc = subprocess.run([sys.executable, "-c", _SCRIPT, json.dumps(CASES)], env=numpy_baseline_env(),
                          capture_output=True, text=True, timeout=300, check=True)
    other = json.loads(proc.stdout.strip().splitlines()[-1])
    here = [json.loads(json.dumps(_numbers(*c))) for c in CASES]
    assert other == here
