"""The feasible-wrench set D of paper 2, eq. (15), and a volume V(D) that means something.

D = {W t : t_min <= t <= t_max} with W = [gamma_1 .. gamma_Na] (14) is a zonotope: the
translate ``W t_min`` of the Minkowski sum of the segments ``[0, (t_max,i - t_min,i) gamma_i]``.
Its 6-D volume is zero whenever N_a < 6 (and the paper's Lemma 1 needs N_a >= 7 for D to be
all of R^6), so the cost term gamma_3 V(D)^{-1} of (29) needs a volume of lower dimension.
Three definitions are offered (``kind``):

``force`` (default, [N^3])
    The 3-D volume of the force part of D, ``F = {sum_i c_i t_i}``: the zonotope of the
    generators ``(t_max,i - t_min,i) c_{a,i}``. It measures in how many *directions*, and how
    strongly, the cables alone can push the object's centre of mass. It vanishes when the
    cables are parallel (phi -> 0 in (34): ``|det[c_1 c_2 c_3]| = (3 sqrt3 / 2) cos(phi)
    sin^2(phi)`` for the Sec. IV formation), which is what the paper describes in Sec. IV-B
    ("D has not zero volume and the UAVs are able to generate forces also along directions other
    than the vertical one"). It is largest at tan^2(phi) = 2, phi = 54.7 deg.
``force_normalized`` (dimensionless)
    ``force`` divided by ``max_i(t_max,i - t_min,i)^3``: the same shape, without the tension
    range's unit, so that gamma_3 weighs a number of order 1 (the other terms of (29) are in N^2).
``wrench_span`` ([N^r])
    The r-dimensional volume of D inside its own span (r = rank W <= 6), with torques divided
    by a length ``L`` [m] so forces and torques share a unit. It does *not* vanish at phi = 0:
    parallel cables at distinct attach points still span r = 3 directions (a force and two
    torques).

The volume of a zonotope with generators G (d, m) of rank r is ``sum over r-subsets S of
|det(U^T G_S)|`` (Shephard, McMullen), U an orthonormal basis of range(G).
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError

Array = NDArray[np.float64]

KINDS = ("force", "force_normalized", "wrench_span")


def zonotope_volume(G: Array, tol: float = 1e-12) -> tuple[float, int]:
    """(volume, r) of the zonotope ``{G s : s in [0, 1]^m}`` inside its r-dimensional span.

    G (d, m). ``r = rank(G)``; a zero matrix gives (0.0, 0).
    """
    G = np.asarray(G, dtype=float)
    if G.size == 0:
        return 0.0, 0
    U, s, _ = np.linalg.svd(G, full_matrices=False)
    r = int(np.sum(s > tol * max(1.0, s[0])))
    if r == 0:
        return 0.0, 0
    Gr = U[:, :r].T @ G  # (r, m): coordinates in the span
    vol = sum(abs(np.linalg.det(Gr[:, list(S)])) for S in combinations(range(G.shape[1]), r))
    return float(vol), r


def zonotope_volumes(G: Array, tol: float = 1e-12) -> tuple[Array, Array]:
    """Batched :func:`zonotope_volume`: G (P, d, m) -> volumes (P,), ranks (P,)."""
    G = np.asarray(G, dtype=float)
    P, d, m = G.shape
    vol = np.zeros(P)
    if G.size == 0:
        return vol, np.zeros(P, dtype=int)
    U, s, _ = np.linalg.svd(G, full_matrices=False)
    rank = np.sum(s > tol * np.maximum(1.0, s[:, :1]), axis=1)
    for r in np.unique(rank):
        if r == 0:
            continue
        sel = np.flatnonzero(rank == r)
        Gr = np.einsum("pdr,pdm->prm", U[sel][:, :, :r], G[sel])
        for S in combinations(range(m), int(r)):
            vol[sel] += np.abs(np.linalg.det(Gr[:, :, list(S)]))
    return vol, rank


def feasible_wrench_volumes(W: Array, t_min: Array, t_max: Array, kind: str = "force",
                            length: float = 1.0) -> Array:
    """Batched :func:`feasible_wrench_volume`: W (P, 6, N_a) -> (P,)."""
    if kind not in KINDS:
        raise ConfigError("volume.kind", f"unknown volume {kind!r} (allowed: {list(KINDS)})")
    dt = np.asarray(t_max, dtype=float) - np.asarray(t_min, dtype=float)
    G = np.asarray(W, dtype=float) * dt[None, None, :]
    if kind == "wrench_span":
        if length <= 0.0:
            raise ConfigError("volume.length", "must be > 0")
        return zonotope_volumes(np.concatenate([G[:, :3], G[:, 3:] / length], axis=1))[0]
    vol, rank = zonotope_volumes(G[:, :3])
    vol = np.where(rank < 3, 0.0, vol)
    return vol / float(dt.max()) ** 3 if kind == "force_normalized" else vol


def feasible_wrench_volume(W: Array, t_min: Array, t_max: Array, kind: str = "force",
                           length: float = 1.0) -> float:
    """V(D) of eq. (15) for the generators W (6, N_a) [gamma_i of (14)] and bounds (N_a,) [N].

    kind: one of :data:`KINDS` (module docstring); length: L [m] of ``wrench_span``.
    For ``force`` kinds with N_a < 3 the force part is at most 2-D and the volume is 0.
    """
    if kind not in KINDS:
        raise ConfigError("volume.kind", f"unknown volume {kind!r} (allowed: {list(KINDS)})")
    dt = np.asarray(t_max, dtype=float) - np.asarray(t_min, dtype=float)
    G = np.asarray(W, dtype=float) * dt[None, :]
    if kind == "wrench_span":
        if length <= 0.0:
            raise ConfigError("volume.length", "must be > 0")
        G = np.vstack([G[:3], G[3:] / length])
        return zonotope_volume(G)[0]
    vol, r = zonotope_volume(G[:3])
    if r < 3:
        return 0.0
    if kind == "force_normalized":
        vol /= float(dt.max()) ** 3
    return vol
