"""Small dense solves on row-major matrices stored flat at an offset (no allocation)."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def cholesky_solve(A, ao, b, bo, n):
    """b[bo:bo + n] = A⁻¹ b for a symmetric positive definite A (row-major at A[ao:], which is
    overwritten by its Cholesky factor)."""
    for j in range(n):
        s = A[ao + n * j + j]
        for k in range(j):
            s -= A[ao + n * j + k] * A[ao + n * j + k]
        ljj = math.sqrt(s)
        A[ao + n * j + j] = ljj
        for i in range(j + 1, n):
            s = A[ao + n * i + j]
            for k in range(j):
                s -= A[ao + n * i + k] * A[ao + n * j + k]
            A[ao + n * i + j] = s / ljj
    for i in range(n):
        s = b[bo + i]
        for k in range(i):
            s -= A[ao + n * i + k] * b[bo + k]
        b[bo + i] = s / A[ao + n * i + i]
    for i in range(n - 1, -1, -1):
        s = b[bo + i]
        for k in range(i + 1, n):
            s -= A[ao + n * k + i] * b[bo + k]
        b[bo + i] = s / A[ao + n * i + i]


@njit(cache=True)
def lu_solve(A, ao, b, bo, n):
    """b[bo:bo + n] = A⁻¹ b by Gaussian elimination with partial pivoting (A row-major at
    A[ao:], overwritten); False where A is singular."""
    for k in range(n):
        piv, best = k, abs(A[ao + n * k + k])
        for i in range(k + 1, n):
            if abs(A[ao + n * i + k]) > best:
                piv, best = i, abs(A[ao + n * i + k])
        if best == 0.0:
            return False
        if piv != k:
            for c in range(n):
                A[ao + n * k + c], A[ao + n * piv + c] = A[ao + n * piv + c], A[ao + n * k + c]
            b[bo + k], b[bo + piv] = b[bo + piv], b[bo + k]
        for i in range(k + 1, n):
            f = A[ao + n * i + k] / A[ao + n * k + k]
            for c in range(k + 1, n):
                A[ao + n * i + c] -= f * A[ao + n * k + c]
            b[bo + i] -= f * b[bo + k]
    for i in range(n - 1, -1, -1):
        s = b[bo + i]
        for c in range(i + 1, n):
            s -= A[ao + n * i + c] * b[bo + c]
        b[bo + i] = s / A[ao + n * i + i]
    return True
