"""Geometry on the unit sphere used by the reconstruction (float64 numpy).

All vectors here are in the canonical frame of a ``Photometry`` (polar axis +Z,
u = (sin θ cos φ, sin θ sin φ, cos θ)); the luminaire frame is d = FRAME @ u.
"""

import math

import numpy as np

GOLDEN = (1.0 + 5.0 ** 0.5) / 2.0


def fibonacci(n):
    """n quasi-uniform unit vectors (spherical Fibonacci lattice)."""
    i = np.arange(n, dtype=np.float64)
    z = 1.0 - (2.0 * i + 1.0) / n
    phi = 2.0 * np.pi * np.mod(i / GOLDEN, 1.0)
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def count_for_spacing(spacing_rad):
    """Lattice size whose mean point spacing is about `spacing_rad`."""
    return max(12, int(math.ceil(4.0 * np.pi / spacing_rad ** 2)))


def angles(u):
    """(θ, φ) in radians, φ in (−π, π]."""
    return np.arctan2(np.hypot(u[..., 0], u[..., 1]), u[..., 2]), np.arctan2(u[..., 1], u[..., 0])


def unit(theta, phi):
    st = np.sin(theta)
    return np.stack(np.broadcast_arrays(st * np.cos(phi), st * np.sin(phi), np.cos(theta)), -1)


def one_minus_cos(alpha):
    """1 − cos α without cancellation."""
    return 2.0 * np.sin(0.5 * alpha) ** 2


def _near_rounds(points, centres, omp):
    """(pi, ci, s) of the (point, centre) pairs closer than the kernel support, in 27 rounds (one
    per neighbour cell of a grid whose cells are the support's chord): see ``pairs``."""
    h = math.sqrt(2.0 * omp)                   # chord of the support radius
    n = int(math.ceil(2.0 / h)) + 3
    cc = np.floor((centres + 1.0) / h).astype(np.int64) + 1
    key = (cc[:, 0] * n + cc[:, 1]) * n + cc[:, 2]
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    # Components as contiguous 1-D arrays, the centres in cell order: numpy gathers rows of an
    # (n, 3) array several times slower than three 1-D takes (the search's main cost).
    cx, cy, cz = (np.ascontiguousarray(centres[order, k]) for k in range(3))
    px, py, pz = (np.ascontiguousarray(points[:, k]) for k in range(3))
    cp = np.floor((points + 1.0) / h).astype(np.int64) + 1
    # Points share cells: search the centres once per distinct point cell and neighbour, not
    # once per point (the same pairs in the same order, at a fraction of the searches).
    cells, inverse = np.unique((cp[:, 0] * n + cp[:, 1]) * n + cp[:, 2], return_inverse=True)
    inverse = inverse.reshape(-1)
    index = np.arange(len(points))
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                k = cells + (dx * n + dy) * n + dz
                lo_cell = np.searchsorted(sorted_key, k, "left")
                cnt = (np.searchsorted(sorted_key, k, "right") - lo_cell)[inverse]
                total = int(cnt.sum())
                if total == 0:
                    continue
                # each candidate's point, and its place in the sorted centres (the point's range)
                pi = np.repeat(index, cnt)
                at = np.arange(total) - (np.cumsum(cnt) - cnt - lo_cell[inverse])[pi]
                ddx = px[pi] - cx[at]
                ddy = py[pi] - cy[at]
                ddz = pz[pi] - cz[at]
                s = 1.0 - (ddx * ddx + ddy * ddy + ddz * ddz) / (2.0 * omp)
                keep = np.flatnonzero(s > 0.0)
                yield pi[keep], order[at[keep]], s[keep]


def pairs(points, centres, omp):
    """All (point, centre) pairs closer than the kernel support, 1 − p = omp.

    Returns (pi, ci, s) with s = (t − p)/(1 − p) ∈ (0, 1], computed from the chord
    |X − Y|² = 2(1 − t) so narrow kernels keep their precision.
    """
    rounds = list(_near_rounds(points, centres, omp)) if len(points) and len(centres) else []
    if not rounds:
        e = np.zeros(0, dtype=np.int64)
        return e, e, np.zeros(0)
    return tuple(np.concatenate(parts) for parts in zip(*rounds))


DENSE_OMP = 0.1      # wider kernels (α > 26°) reach over 5 % of the sphere: all pairs in blocks


def kernel_sum(points, centres, weights, omp, block=1 << 21):
    """Σ over centres of weight · s² at each point (s as in ``pairs``), without keeping the pairs.
    Wide kernels are summed densely over blocks of points (s = 1 − (1 − t)/omp: for these
    supports the cosine t loses nothing): 9× faster than the search at α = 90°, 3× at 45°
    (measured; about even at the 26° threshold)."""
    out = np.zeros(len(points))
    if not (len(points) and len(centres)):
        return out
    if omp < DENSE_OMP:
        for pi, ci, s in _near_rounds(points, centres, omp):
            out += np.bincount(pi, weights[ci] * (s * s), minlength=len(points))
        return out
    step = max(1, block // len(centres))
    for a in range(0, len(points), step):
        s = np.maximum(1.0 - (1.0 - points[a:a + step] @ centres.T) / omp, 0.0)
        out[a:a + step] = (s * s) @ weights
    return out


def tangent_frames(c):
    """Two unit tangents orthogonal to each centre (rows of c)."""
    a = np.where(np.abs(c[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    t1 = np.cross(c, a)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(c, t1)
    return t1, t2


def level_matrix(domain, points, centres, omp):
    """The (point, kernel, value) triples of one level's kernels at points: each kernel's images
    under the domain's symmetry, folded back to its owner."""
    entries, owner = domain.images(centres)
    pi, ei, s = pairs(points, entries, omp)
    return pi, owner[ei], s * s


def evaluate_levels(domain, levels, u_folded):
    """The raw kernel sum of fitted levels at folded canonical unit vectors (float64)."""
    out = np.zeros(len(u_folded))
    for lv in levels:
        entries, owner = domain.images(lv.centres)
        out += kernel_sum(u_folded, entries, lv.weight[owner], lv.omp)
    return out
