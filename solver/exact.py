"""Small products and norms whose round-off does not depend on the machine.

numpy hands ``a @ b`` and ``np.linalg.norm`` of float64 arrays to BLAS, whatever their size, and
OpenBLAS picks its kernels by CPU (SkylakeX on AVX-512 Intel, Haswell or Zen on others): the
same 3x3 product or 3-vector norm then differs in its last bit from one machine to the next.
A run's path (its drive, its force history, its separation test) is sensitive to that: a last-bit
difference in the driven node's rotation can flip a Newton decision (measured: Table 6 run 33 at
default fidelity took 721 Newton iterations with OpenBLAS's Zen kernels and 722 with SkylakeX's).
The functions here use numpy's own loops (einsum without optimisation, which never calls BLAS)
and correctly rounded sums (math.fsum), so a run gives the same numbers on every x86-64 machine.
"""
from __future__ import annotations

import math

import numpy as np


def matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b for stacks of small matrices (..., m, k) @ (..., k, n), without BLAS."""
    return np.einsum("...ij,...jk->...ik", a, b)


def matvec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """a @ x for a matrix (m, k) (or a stack) and a vector (k,), without BLAS."""
    return np.einsum("...ij,...j->...i", a, x)


def dot(a: np.ndarray, b: np.ndarray) -> float:
    """sum(a * b) of two vectors, correctly rounded."""
    return math.fsum(np.multiply(a, b).tolist())


def norm(a: np.ndarray) -> float:
    """Euclidean norm of a vector, from its correctly rounded sum of squares."""
    return math.sqrt(dot(a, a))
