"""Dynamic programming over the formation state s = (phi, phidot), paper 2, eqs. (31)-(32).

Discrete dynamics (forward Euler, (31)): ``phi_{k+1} = phi_k + T phidot_k`` and
``phidot_{k+1} = phidot_k + T phiddot_k``; the decision at step k is ``phidot_{k+1}`` on the
phidot grid. Cost ``J = sum_{k=0}^{K-1} T l(k, phi_k)`` (the stage cost depends on (k, phi) only,
see :mod:`.allocation`). Constraints: phi inside its grid's range, phidot on its grid
(|phidot| <= phidot_max), optional |phiddot| <= phiddot_max, free or fixed boundary values.

Two exact recursions:

* no phiddot bound: any ``phidot_{k+1}`` is reachable from any ``phidot_k``, so the optimal
  cost-to-go depends on phi only: ``V_k(phi) = T l(k, phi) + min_j V_{k+1}(phi + T phidot_j)``
  (1-D value function, O(n_phi n_phidot) per step);
* with a bound (window of w grid cells on phidot):
  ``J_k(phi, j) = T l(k, phi) + min_{|j'-j| <= w} J_{k+1}(phi + T phidot_j, j')``
  (sliding-window minimum over j', then the shift in phi).

Grids: phi is uniform with spacing h. When ``T dphidot`` is a multiple of h the lattice is
closed under the dynamics ("aligned") and the DP is exact on it (tested against brute-force
enumeration). Otherwise ``phi + T phidot_j`` falls between nodes and the value function is
interpolated linearly in phi (a semi-Lagrangian scheme); the reported J is then recomputed
along the executed path with exact stage costs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import minimum_filter1d

Array = NDArray[np.float64]

_SNAP = 1e-9


@dataclass(frozen=True)
class Grid:
    """phi (n_phi,) uniform [rad]; phidot (n_phidot,) uniform [rad/s]; T [s]."""

    phi: Array
    phidot: Array
    T: float

    @property
    def h(self) -> float:
        """phi spacing [rad]."""
        return float(self.phi[1] - self.phi[0]) if len(self.phi) > 1 else 1.0

    def shifts(self) -> tuple[Array, Array]:
        """(o_j, w_j): ``phi_i + T phidot_j`` lies at index ``i + o_j + w_j``, 0 <= w_j < 1."""
        f = self.T * self.phidot / self.h
        o = np.floor(f + _SNAP)
        w = f - o
        w[w < _SNAP] = 0.0
        return o.astype(int), w

    @property
    def aligned(self) -> bool:
        """True when every ``phi_i + T phidot_j`` is a grid node (or outside the grid)."""
        return bool(np.all(self.shifts()[1] == 0.0))


@dataclass(frozen=True)
class Boundary:
    """Boundary values: None = free. phi values must lie on the phi grid (within h/2; snapped)."""

    phi0: float | None = None
    phif: float | None = None
    phidot0: float | None = 0.0
    phidotf: float | None = 0.0


@dataclass(frozen=True)
class DPResult:
    """ok: a feasible path exists; J: its DP value [cost units * s]; phi, phidot (K,): the path;
    i0: index of phi_0 on the grid; J_start (n_phi,): the optimal cost from each phi_0
    (inf where infeasible), for the "all possible starting configurations" of Sec. IV-A."""

    ok: bool
    J: float
    phi: Array
    phidot: Array
    i0: int
    J_start: Array


def _index(grid: Grid, value: float, name: str) -> int:
    i = int(round((value - grid.phi[0]) / grid.h))
    if not (0 <= i < len(grid.phi)) or abs(grid.phi[i] - value) > 0.5 * grid.h + 1e-12:
        raise ValueError(f"{name} = {value} is outside the phi grid [{grid.phi[0]}, {grid.phi[-1]}]")
    return i


def _shift_matrix(V: Array, o: Array, w: Array) -> Array:
    """S[j, i, ...] = V at index i + o_j + w_j (linear interpolation; inf outside). V (n, ...)."""
    n = V.shape[0]
    pad = int(np.abs(o).max()) + 2
    inf = np.full((pad,) + V.shape[1:], np.inf)
    Vp = np.concatenate([inf, V, inf])
    idx = np.arange(n)[None, :] + o[:, None] + pad  # (nj, n)
    A = Vp[idx]
    if not np.any(w > 0.0):
        return A
    Bv = Vp[idx + 1]
    ww = w.reshape((-1, 1) + (1,) * (V.ndim - 1))
    with np.errstate(invalid="ignore"):
        return np.where(ww > 0.0, (1.0 - ww) * A + ww * Bv, A)


def _shift_point(V: Array, grid: Grid, phi: float) -> Array:
    """V (n, ...) interpolated at phi + T phidot_j for every j -> (nj, ...)."""
    f = (phi - grid.phi[0] + grid.T * grid.phidot) / grid.h
    i0 = np.floor(f + _SNAP).astype(int)
    w = f - i0
    w[w < _SNAP] = 0.0
    out = np.full((len(f),) + V.shape[1:], np.inf)
    n = V.shape[0]
    for j in range(len(f)):
        if 0 <= i0[j] < n and (w[j] == 0.0 or i0[j] + 1 < n):
            out[j] = V[i0[j]] if w[j] == 0.0 else (1.0 - w[j]) * V[i0[j]] + w[j] * V[i0[j] + 1]
    return out


def _shift_diag(S: Array, o: Array, w: Array) -> Array:
    """D[i, j] = S at (i + o_j + w_j, j), linear in the first index, inf outside. S (n, nj)."""
    n, nj = S.shape
    pad = int(np.abs(o).max()) + 2
    Sp = np.concatenate([np.full((pad, nj), np.inf), S, np.full((pad, nj), np.inf)])
    idx = np.arange(n)[:, None] + o[None, :] + pad
    cols = np.arange(nj)[None, :]
    A = Sp[idx, cols]
    if not np.any(w > 0.0):
        return A
    with np.errstate(invalid="ignore"):
        return np.where(w[None, :] > 0.0, (1.0 - w[None, :]) * A + w[None, :] * Sp[idx + 1, cols], A)


_BIG = 1e300  # finite stand-in for +inf inside the recursion (no inf - inf in the blend)


class _Gather1D:
    """``min_j V(i + o_j + w_j)`` for every i, with the gather indices built once."""

    def __init__(self, n: int, o: Array, w: Array) -> None:
        self.pad = int(np.abs(o).max()) + 2
        self.idx = np.arange(n)[None, :] + o[:, None] + self.pad
        self.w = w[:, None]
        self.blend = bool(np.any(w > 0.0))
        self.buf = np.full(n + 2 * self.pad, _BIG)

    def min(self, V: Array) -> Array:
        self.buf[self.pad:-self.pad] = V
        A = self.buf[self.idx]
        if self.blend:
            A = A + self.w * (self.buf[self.idx + 1] - A)
        return A.min(axis=0)


def _grid_index(grid: Grid, value: float | None, name: str) -> int | None:
    if value is None:
        return None
    j = int(np.argmin(np.abs(grid.phidot - value)))
    if abs(grid.phidot[j] - value) > 1e-9:
        raise ValueError(f"{name} = {value} is not on the phidot grid")
    return j


def solve(stage: Array, grid: Grid, bc: Boundary = Boundary(), phiddot_max: float | None = None) -> DPResult:
    """Optimal formation path for the stage costs ``stage`` (K, n_phi) = l(k, phi_i) (inf =
    excluded state). Raises ValueError for boundary values off the grids; an infeasible problem
    is ``ok=False``."""
    K, n = stage.shape
    T = grid.T
    o, w = grid.shifts()
    nj = len(grid.phidot)
    j0 = _grid_index(grid, bc.phidot0, "phidot0")
    jf = _grid_index(grid, bc.phidotf, "phidotf")
    Tl = T * stage
    last = Tl[-1].copy()
    if bc.phif is not None:
        last[np.arange(n) != _index(grid, bc.phif, "phif")] = np.inf
    window = None
    if phiddot_max is not None and nj > 1:
        window = int(np.floor(phiddot_max * T / (grid.phidot[1] - grid.phidot[0]) + _SNAP))
        if window >= nj - 1:
            window = None  # the bound does not bind on this grid
    if window is None:
        # 1-D value function: V_k(phi) = T l(k, phi) + min_j V_{k+1}(phi + T phidot_j)
        V = np.empty((K, n))
        V[-1] = last  # phidot_{K-1} (= phidotf) is reachable from any phidot_{K-2}
        step = _Gather1D(n, o, w)
        Tb = np.minimum(Tl, _BIG)
        Vb = np.minimum(last, _BIG)
        for k in range(K - 2, -1, -1):
            Vb = np.minimum(Tb[k] + step.min(Vb), _BIG)
            V[k] = np.where(Vb >= _BIG, np.inf, Vb)
        if K == 1:
            start = last
        else:
            S0 = _shift_matrix(V[1], o, w)
            start = Tl[0] + (S0[j0] if j0 is not None else S0.min(axis=0))
    else:
        # 2-D: J_k(i, j) = T l(k, i) + min_{|j'-j| <= window} J_{k+1}(i + shift_j, j')
        J = np.full((n, nj), np.inf)
        cols = [jf] if jf is not None else slice(None)
        J[:, cols] = last[:, None]
        Js = [J]
        for k in range(K - 2, -1, -1):
            Sw = minimum_filter1d(J, size=2 * window + 1, axis=1, mode="constant", cval=np.inf)
            J = Tl[k][:, None] + _shift_diag(Sw, o, w)
            Js.append(J)
        Js.reverse()
        start = J[:, j0] if j0 is not None else J.min(axis=1)
    if bc.phi0 is not None:
        i_fixed = _index(grid, bc.phi0, "phi0")
        start = np.where(np.arange(n) == i_fixed, start, np.inf)
    i0 = int(np.argmin(start))
    if not np.isfinite(start[i0]):
        return DPResult(False, float("inf"), np.full(K, np.nan), np.full(K, np.nan), -1, start)
    phi = np.empty(K)
    phid = np.zeros(K)
    phi[0] = grid.phi[i0]
    if window is None:
        for k in range(K - 1):
            if k > 0:
                phi[k] = phi[k - 1] + T * phid[k - 1]
            if k == 0 and j0 is not None:
                phid[0] = grid.phidot[j0]
            else:
                phid[k] = grid.phidot[int(np.argmin(_shift_point(V[k + 1], grid, phi[k])))]
    else:
        jcur = j0 if j0 is not None else int(np.argmin(Js[0][i0]))
        phid[0] = grid.phidot[jcur]
        for k in range(1, K):
            phi[k] = phi[k - 1] + T * phid[k - 1]
            i = int(np.clip(round((phi[k] - grid.phi[0]) / grid.h), 0, n - 1))
            lo, hi = max(0, jcur - window), min(nj, jcur + window + 1)
            jcur = lo + int(np.argmin(Js[k][i, lo:hi]))
            phid[k] = grid.phidot[jcur]
    if K > 1:
        phi[K - 1] = phi[K - 2] + T * phid[K - 2]
        if window is None:
            phid[K - 1] = grid.phidot[jf] if jf is not None else 0.0
    return DPResult(True, float(start[i0]), phi, phid, i0, start)
