"""Pair-to-particle sums through the pair incidence matrix (one column per pair: +1 at its
first particle, -1 at its second when that one is free; +1 at both for the torques of
tangential forces, which turn both partners the same way).

The matrix is kept in compressed-column form and applied with SciPy's compiled kernel
directly: built at every neighbour-list rebuild and applied at every step, it would otherwise
pay the sparse-matrix constructor's validation and the operator dispatch each time. Where
that kernel is not available the public ``scipy.sparse`` product is used instead.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

try:  # compiled kernel of scipy.sparse: y += A @ x for a CSC matrix
    from scipy.sparse._sparsetools import csc_matvec as _csc_matvec

    _HAS_KERNEL = True
except ImportError:  # pragma: no cover - depends on the SciPy build
    _HAS_KERNEL = False


class Incidence:
    """Sums complex pair values onto ``n_rows`` particles: +v at row i, ``reaction`` * v at
    row j (-v, Newton's third law, unless said), in the precision ``dtype`` (complex128 or
    complex64) of the values."""

    def __init__(
        self,
        rows_i: np.ndarray,
        rows_j: np.ndarray | None,
        n_rows: int,
        dtype: type = np.complex128,
        reaction: float = -1.0,
    ) -> None:
        size = len(rows_i)
        self.shape = (int(n_rows), size)
        if rows_j is None:
            self.indptr = np.arange(size + 1, dtype=np.int32)
            indices, data = rows_i, np.ones(size)
        else:
            free_j = rows_j >= 0
            self.indptr = np.zeros(size + 1, np.int32)
            np.cumsum(1 + free_j, out=self.indptr[1:])
            keep = np.column_stack((np.ones(size, bool), free_j)).ravel()
            indices = np.column_stack((rows_i, rows_j)).ravel()[keep]
            data = np.column_stack((np.ones(size), np.full(size, reaction))).ravel()[keep]
        self.indices = indices.astype(np.int32)
        self.data: np.ndarray = data.astype(dtype)
        self._out: np.ndarray = np.empty(self.shape[0], dtype)
        self._matrix = (
            None
            if _HAS_KERNEL
            else sp.csc_matrix((self.data, self.indices, self.indptr), shape=self.shape)
        )

    def sum(self, values: np.ndarray) -> np.ndarray:
        """Per-particle sums of ``values`` (complex, one per pair), into the same array at
        every call (valid until the next call)."""
        if self._matrix is not None:
            sums: np.ndarray = self._matrix @ values
            return sums
        out = self._out
        out.fill(0.0)
        _csc_matvec(self.shape[0], self.shape[1], self.indptr, self.indices, self.data, values, out)
        return out

    def to_scipy(self) -> sp.csc_matrix:
        """The same matrix as a ``scipy.sparse`` object (for checks and analysis)."""
        return sp.csc_matrix((self.data, self.indices, self.indptr), shape=self.shape)
