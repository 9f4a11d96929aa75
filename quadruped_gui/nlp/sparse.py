"""Variable layout and sparse blocks of the NLP.

A constraint group declares its Jacobian (and Hessian) as named ``Block`` s, each a small
dense/diagonal/lower-triangular pattern repeated at N positions.  The values of a
block are computed for all N positions in one numpy call and paired with the block by
name (``take_blocks``), never by list position.  ``Assembler`` turns the declared
blocks into one fixed triplet structure with duplicates summed.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..srbd import NB, NU, NX, P0, Q0, V0, W0

INF = 1e20  # IPOPT's "no bound"

# The accurate transcription's layout (``accurate``; its compiled kernels take the same).
#: midpoint variables per interval ``y_k = [q_m (4), ω_m (3)]`` and their offsets
N_MID = 7
MID_Q0, MID_W0 = 0, 4
#: its dynamics rows per interval: ``[p, v, q, ω]`` at the body states' offsets (``srbd``),
#: then ``ω_m`` (3) and ``q_m`` (4)
R_P, R_V, R_Q, R_W = P0, V0, Q0, W0
R_W_MID = NB
R_Q_MID = R_W_MID + 3
NROWS_ACCURATE = R_Q_MID + 4


@functools.lru_cache(maxsize=None)
def pattern(m: int, n: int, kind: str):
    """Row and column indices (each (nnz,), read-only) of an m × n ``"dense"``,
    ``"diag"`` or ``"lower"`` pattern.  Built once per shape: a problem declares a few
    dozen blocks of a handful of shapes, and building them anew was a good share of
    its set-up (``QuadrupedNLP``; BENCHMARKS.md, "Per-solve overheads")."""
    i, j = _pattern(m, n, kind)
    i, j = np.ravel(i).copy(), np.ravel(j).copy()
    i.flags.writeable = j.flags.writeable = False
    return i, j


def _pattern(m: int, n: int, kind: str):
    if kind == "dense":
        i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    elif kind == "diag":
        i = j = np.arange(min(m, n))
    elif kind == "lower":
        i, j = np.tril_indices(m)
    else:  # pragma: no cover - programming error
        raise ValueError(kind)
    return i, j


@dataclass
class Block:
    """A block repeated N times: ``rows0`` (N,) + pattern rows, ``cols0`` (N,) + pattern
    columns.  ``take(values)`` picks the pattern's entries from (N, m, n) values."""

    rows0: np.ndarray
    cols0: np.ndarray
    m: int
    n: int
    kind: str = "dense"

    def __post_init__(self):
        self.pi, self.pj = pattern(self.m, self.n, self.kind)
        self.flat = self.pi * self.n + self.pj  # the pattern in a row-major (m, n) block
        self.full = len(self.flat) == self.m * self.n

    def rows(self) -> np.ndarray:
        return (np.asarray(self.rows0)[:, None] + self.pi[None, :]).ravel()

    def cols(self) -> np.ndarray:
        return (np.asarray(self.cols0)[:, None] + self.pj[None, :]).ravel()

    def take(self, values: np.ndarray) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        if values.ndim == 0:
            return np.full(len(self.rows0) * len(self.pi), float(values))
        N = len(self.rows0)
        if values.shape == (N, self.m, self.n):  # one value block per position: no broadcast
            flat = values.reshape(N, self.m * self.n)
            return flat.ravel() if self.full else flat[:, self.flat].ravel()
        values = np.broadcast_to(values, (N, self.m, self.n))
        return values[:, self.pi, self.pj].ravel()


def take_blocks(blocks: dict[str, Block], parts: dict[str, np.ndarray], owner: str = "") -> list[np.ndarray]:
    """Raw values of every block, in the blocks' declared order, each taken from the
    part of the same name; the two must name exactly the same blocks."""
    if parts.keys() != blocks.keys():
        missing = sorted(set(blocks) - set(parts))
        extra = sorted(set(parts) - set(blocks))
        raise ValueError(f"{owner}: block values do not match the declared blocks "
                         f"(missing {missing}, undeclared {extra})")
    return [blk.take(parts[name]) for name, blk in blocks.items()]


class Assembler:
    """Fixed triplet structure from blocks, with duplicates summed.

    ``structure`` is declared once from the blocks (never from computed values), and
    ``values(raw)`` maps the blocks' raw values, in block order, onto it.
    """

    def __init__(self, rows: np.ndarray, cols: np.ndarray, ncols: int, lower: bool = False):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        if lower:
            rows, cols = np.maximum(rows, cols), np.minimum(rows, cols)
        keys = rows * ncols + cols
        uniq, inverse = np.unique(keys, return_inverse=True)
        self.n_raw = len(keys)
        self.nnz = len(uniq)
        self.rows = (uniq // ncols).astype(np.int32)
        self.cols = (uniq % ncols).astype(np.int32)
        self.inverse = inverse.ravel()

    def values(self, raw: np.ndarray) -> np.ndarray:
        return np.bincount(self.inverse, weights=raw, minlength=self.nnz)


class Layout:
    """Index arithmetic of ``z``: state ``x_k`` at ``25k``, force ``u_k`` at ``25K + 12k``,
    for a transcription with midpoint variables (``n_mid`` per interval) the midpoint
    ``y_k`` at ``37K − 12 + n_mid k``."""

    def __init__(self, n_knots: int, n_mid: int = 0):
        self.K = n_knots
        self.n_mid = n_mid
        self.n_x = NX * n_knots
        self.n_xu = self.n_x + NU * (n_knots - 1)
        self.n_xum = self.n_xu + n_mid * (n_knots - 1)
        self.n = self.n_xum

    def x(self, k, offset: int = 0) -> np.ndarray:
        return NX * np.asarray(k) + offset

    def u(self, k, offset: int = 0) -> np.ndarray:
        return self.n_x + NU * np.asarray(k) + offset

    def mid(self, k, offset: int = 0) -> np.ndarray:
        return self.n_xu + self.n_mid * np.asarray(k) + offset

    def split(self, z: np.ndarray):
        """``xs`` (K, 25), ``us`` (K−1, 12) views of ``z``."""
        return z[:self.n_x].reshape(self.K, NX), z[self.n_x:self.n_xu].reshape(self.K - 1, NU)

    def split_mid(self, z: np.ndarray) -> np.ndarray:
        """The midpoint variables (K−1, n_mid) of ``z`` (an empty (K−1, 0) without them)."""
        return z[self.n_xu:self.n_xum].reshape(self.K - 1, self.n_mid)
