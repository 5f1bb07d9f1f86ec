"""The grid selection's cached tables (emitters.sampling.lightgrid): alias tables that give back
their pmf exactly, every luminaire kept in play, the cell weights against a float64 computation
written here, and the Dr.Jit sampler's frequencies against its own pdf."""

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from emitters.sampling import lightgrid


def test_alias_tables_give_back_their_probabilities_exactly():
    rng = np.random.default_rng(3)
    pmf = rng.random((200, 23)) ** 6
    pmf[7] = 0.0
    pmf[7, 5] = 1.0                          # a single luminaire takes all
    pmf /= pmf.sum(axis=1, keepdims=True)
    threshold, alias = lightgrid.alias_tables(pmf)
    n = pmf.shape[1]
    back = np.zeros_like(pmf)
    for r in range(len(pmf)):
        for k in range(n):                   # slot k: kept with its threshold, else its alias
            back[r, k] += threshold[r, k] / n
            back[r, alias[r, k]] += (1.0 - threshold[r, k]) / n
    np.testing.assert_allclose(back, pmf, rtol=1e-9, atol=1e-15)


def _lamps():
    """Nine downlights on a 2 m grid 3 m up (nadir −z), the middle one yawed and brighter."""
    pos = np.array([[2.0 * i + 0.3, 2.0 * j + 0.45, 2.9] for j in range(3) for i in range(3)])
    rows = np.tile(np.diag([1.0, -1.0, -1.0]), (9, 1, 1))
    lum = np.ones(9)
    lum[4] = 3.0
    return pos, rows, lum


def _candela(x, y, z):
    return 100.0 * np.maximum(z, 0.0) ** 2 + 10.0 * np.maximum(x, 0.0)     # asymmetric in C


def test_cell_weights_equal_a_float64_computation_and_keep_every_luminaire():
    pos, rows, lum = _lamps()
    grid = lightgrid.build(pos, rows, lum, _candela, budget=9 * 7 * 64)
    lo, size, dims = grid["lo"], grid["size"], grid["dims"]
    assert np.prod(dims) <= 64 and np.all(lo <= pos.min(axis=0)) and np.all(lo + size * dims >= pos.max(axis=0))
    rng = np.random.default_rng(0)
    for cell in rng.choice(int(np.prod(dims)), 6, replace=False):
        ix, iy, iz = cell % dims[0], cell // dims[0] % dims[1], cell // (dims[0] * dims[1])
        corner = lo + size * np.array([ix, iy, iz])
        points = [corner + size * np.array(c) for c in np.ndindex(2, 2, 2)] + [corner + 0.5 * size]
        for bucket, axis in enumerate([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], None]):
            w = np.zeros(9)
            for p in points:
                for i in range(9):
                    d = pos[i] - p
                    dist = np.sqrt(d @ d)
                    local = rows[i] @ (-d / dist)
                    cos = 1.0 if axis is None else max(float(np.dot(axis, d / dist)), 0.0) + 0.05
                    w[i] = max(w[i], lum[i] * _candela(*local) / dist ** 2 * cos)
            row = cell * lightgrid.BUCKETS + bucket
            share = (1.0 - lightgrid.MIX) * w / w.sum()
            near = grid["near"][row]
            # the leaders are the largest weights (compared by weight: equal ones may go either way)
            np.testing.assert_allclose(np.sort(w[near]), np.sort(w)[-lightgrid.NEAR:], rtol=1e-4)
            rest = np.setdiff1d(np.arange(9), near)
            assert grid["others"][row] == pytest.approx(w[rest].sum(), rel=1e-4)
            alpha = share[near].sum()
            assert grid["alpha"][row] == pytest.approx(alpha, rel=1e-5)
            q = grid["pmf"][row]
            uniform = (1.0 - share[rest].sum() / (1.0 - alpha)) / 9       # what the table does not name
            np.testing.assert_allclose(q[rest], share[rest] / (1.0 - alpha) + uniform, rtol=1e-5)
            np.testing.assert_allclose(q[near], uniform, rtol=1e-5)
            assert q.sum() == pytest.approx(1.0, abs=1e-6)
            assert np.all(q > 0)           # every luminaire in play: the estimator stays unbiased


def test_sampled_frequencies_match_the_pdf_and_its_fresh_uniform_is_uniform():
    pos, rows, lum = _lamps()
    grid = lightgrid.LightGrid(lightgrid.build(pos, rows, lum, _candela, budget=9 * 7 * 64))
    m = 1 << 18
    P = mi.Point3f(1.3, 2.6, 0.0)
    N = mi.Vector3f(0.0, 0.0, 1.0)
    pos_j = mi.Point3f(*[mi.Float(pos[:, k].astype(np.float32)) for k in range(3)])

    def weight(i):                            # any exact weight: here Y / d²
        d = dr.gather(mi.Point3f, pos_j, i) - P
        return dr.gather(mi.Float, mi.Float(lum.astype(np.float32)), i) / dr.squared_norm(d)
    u = (dr.arange(mi.Float, m) + 0.5) / m
    index, prob, v = grid.sample(P, N, u, weight)
    pdf = np.array([float(np.array(grid.pdf(P, N, mi.UInt32(i), weight))[0]) for i in range(9)])
    assert pdf.sum() == pytest.approx(1.0, abs=1e-6)
    freq = np.bincount(np.array(index), minlength=9) / m
    np.testing.assert_allclose(freq, pdf, atol=2e-5)
    np.testing.assert_allclose(np.array(prob), pdf[np.array(index)], rtol=1e-6)
    counts = np.histogram(np.array(v), bins=16, range=(0, 1))[0]
    assert np.abs(counts / (m / 16) - 1).max() < 0.02
