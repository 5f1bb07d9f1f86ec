"""Cached selection distributions (the ``grid`` selection of ``photometric_array`` and
``photometric_panels``): per cell of a grid around the luminaires and per receiver-normal bucket,
a distribution over the luminaires made once, at first use, and at every light sample a few
gathers, with each cell's leading luminaires split by their exact weights at the receiver.

The light tree (``lighttree``) decides at every shading point and pays for it on every sample:
a descent of node importances, then the exact weights of a leaf's luminaires, ≈ 190–270 ns a
sample at N = 256 against ≈ 17–23 ns for a uniform pick (docs/benchmarks.md). Here, for every
cell and bucket, the weight of luminaire i is

    w_i = max over the cell's 8 corners and its centre of  Y_i I_i(ω) / d² · (cos⁺θ + ε)

(Y_i the luminance of its colour × scale, I_i its candela toward the point from a 128 × 128
octahedral table of its solid whose texels hold the largest of 2 × 2 samples, d the distance,
at least ``d_floor``; θ the angle between the bucket's axis and the direction to the luminaire,
ε the tree's receiver-cosine floor; the seventh bucket, for receivers without a normal, drops
the cosine). Its share s_i = (1 − MIX) w_i / Σw. Then per row (cell × bucket):

- the ``leading`` largest (S) are chosen among, with probability α, in proportion to their
  exact weights at the receiver (``weight``, given by the emitter), α the larger of
  (1 − MIX) Σ_S w / (Σ_S w + W_rest), their exact weight against the cached weight W_rest of
  all the others (a cached maximum, so it errs low; it takes a luminaire's hot spot, where the
  leader's weight at the receiver dwarfs the cell's), and (1 − MIX) s_S, their cached share;
- the rest, with probability 1 − α, from a cached pmf q: the next largest shares up to ``TOP``
  named in a Walker alias table (Vose's construction), and whatever share is left (MIX, at
  least) picked uniformly among all N;

so p(i) = α [i ∈ S] w_i / Σ_S w + (1 − α) q(i), exact, and what ``pdf`` returns (MIS and light
tracing stay unbiased; every luminaire keeps at least MIX² / N). A sample costs a cell
index, ``leading`` exact weights and four gathers. ``leading`` = 0 is the cached pmf alone.

A receiver's bucket is its normal's dominant axis and sign (±x, ±y, ±z). Receivers outside the
grid use the nearest cell (still unbiased; a coarser choice). The grid covers the luminaires'
box, widened across their mean nadir by their spacing, stretched along it by ``reach`` (where
their light lands) and rounded out to whole metres (a luminaire moved a little keeps the
cells), in as many cells as ``BUDGET`` entries (cells × buckets × N) allow. The build is numpy
(it may run while Mitsuba records a kernel, where Dr.Jit cannot evaluate), on a thread per core.
"""

import os
from concurrent.futures import ThreadPoolExecutor

import drjit as dr
import mitsuba as mi
import numpy as np

from photometry.solid import octahedral_to_unit, unit_to_octahedral

from .lighttree import EPSILON_COS

BUCKETS = 7                                  # ±x, ±y, ±z by the normal's dominant axis; no normal
MIX = 1e-3                                   # uniform share of every cell's distribution (as the tree's OUTSIDE)
BUDGET = 1 << 22                             # table entries (cells × buckets × N), at most (half past 64)
MAX_CELLS = 1 << 15
TOP = 16                                     # luminaires a cell's alias table names (the rest: uniform)
NEAR = 2                                     # a cell's leading luminaires, chosen among by exact weights
WORKERS = max(1, min(os.cpu_count() or 1, 8))


def spacing(positions):
    """A typical distance between neighbouring luminaires (m): the box's measure per luminaire
    over its non-degenerate axes."""
    extent = positions.max(axis=0) - positions.min(axis=0)
    wide = extent[extent > 1e-3 * max(float(extent.max()), 1e-9)]
    if len(positions) < 2 or not len(wide):
        return 1.0
    return float((np.prod(wide) / len(positions)) ** (1.0 / len(wide)))


def region(positions, axes):
    """The box (lo, hi) the grid covers: the luminaires' box widened across their mean nadir by
    their spacing (at least 1 m) and by 1 m along it, then stretched along it by ``reach`` = 3
    spacings (4 … 30 m), where their light lands; where the nadirs disagree, by ``reach`` every
    way. Rounded out to whole metres, so that a luminaire moved a little (a finite difference,
    a design step) keeps the cells where they were and the samples they give."""
    step = spacing(positions)
    across, reach = max(step, 1.0), float(np.clip(3.0 * step, 4.0, 30.0))
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    mean = axes.mean(axis=0)
    if np.linalg.norm(mean) > 0.5:
        nadir = mean / np.linalg.norm(mean)
        margin = across * (1.0 - np.abs(nadir)) + np.abs(nadir)
        lo, hi = lo - margin, hi + margin
        lo, hi = np.minimum(lo, lo + reach * nadir), np.maximum(hi, hi + reach * nadir)
    else:
        lo, hi = lo - reach, hi + reach
    return np.floor(lo), np.ceil(hi)


def layout(lo, hi, n_members, budget=BUDGET):
    """Cells of the box: (cell size per axis, cells per axis), cubic where the box allows,
    budget / (N · BUCKETS) of them (half that beyond 64 luminaires, whose build would otherwise
    take a first render's time: 0.17 s for 256; at most ``MAX_CELLS``)."""
    if n_members > 64:                # (the build's time goes with the entries: a first render's share)
        budget //= 2
    cells = int(max(1, min(MAX_CELLS, budget // (n_members * BUCKETS))))
    extent = np.maximum(hi - lo, 1e-6)
    size = (np.prod(extent) / cells) ** (1.0 / 3.0)
    while True:
        dims = np.clip(np.ceil(extent / size), 1, 1024).astype(np.int64)
        if np.prod(dims) <= cells:
            return extent / dims, dims
        size *= 1.05


def _points(lo, size, dims):
    """The grid's corners (nz + 1, ny + 1, nx + 1, 3) and its cells' centres (nz, ny, nx, 3)."""
    def grid(offset, count):
        axes = [lo[a] + size[a] * (np.arange(count[a]) + offset) for a in range(3)]
        z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
        return np.stack([x, y, z], axis=-1)
    return grid(0.0, dims + 1), grid(0.5, dims)


def bucket_factors(w):
    """(cos⁺ θ + ε) of unit directions w (3 arrays) toward the luminaires, θ from each of the six
    axis buckets' axes (+x, −x, +y, −y, +z, −z), and 1 for the seventh: (BUCKETS, …), float32."""
    out = np.ones((BUCKETS,) + w[0].shape, dtype=np.float32)
    for axis in range(3):
        out[2 * axis] = np.maximum(w[axis], 0.0) + EPSILON_COS
        out[2 * axis + 1] = np.maximum(-w[axis], 0.0) + EPSILON_COS
    return out


_TABLES = {}                                 # id(solid) → (solid, its table), once per file and process
TABLE = 128                                  # the tabulated solids' octahedral maps: TABLE × TABLE
ISOTROPIC = np.ones((TABLE, TABLE), dtype=np.float32)


def candela_table(solid):
    """``tabulate``d once per solid and process."""
    if id(solid) not in _TABLES:
        _TABLES[id(solid)] = (solid, tabulate(solid))
    return _TABLES[id(solid)][1]


def tabulate(solid, size=TABLE):
    """A solid's candela on a size × size octahedral map of its local directions, each texel the
    largest of 2 × 2 samples in it (numpy): the grid's weights read it by nearest texel."""
    return tabulate_function(lambda x, y, z: solid.evaluate(np.stack([x, y, z], axis=-1).reshape(-1, 3)), size)


def tabulate_function(candela, size=TABLE):
    """``tabulate`` for a candela function of local directions (x, y, z) (numpy)."""
    m = 2 * size
    c = (np.arange(m) + 0.5) / m * 2.0 - 1.0
    py, px = np.meshgrid(c, c, indexing="ij")
    d = octahedral_to_unit(px, py)
    values = np.asarray(candela(d[..., 0], d[..., 1], d[..., 2]), dtype=np.float64).reshape(m, m)
    return np.maximum(values.reshape(size, 2, size, 2).max(axis=(1, 3)), 0.0).astype(np.float32)


def table_lookup(table, x, y, z):
    """Nearest texel of a ``tabulate``d table toward local directions (x, y, z) (numpy arrays)."""
    size = table.shape[0]
    z = np.where((x == 0) & (y == 0) & (z == 0), 1.0, z)         # (a point on the luminaire)
    px, py = unit_to_octahedral((x, y, z))
    i = np.clip(((px + 1.0) * (0.5 * size)).astype(np.int32), 0, size - 1)
    j = np.clip(((py + 1.0) * (0.5 * size)).astype(np.int32), 0, size - 1)
    return table[j, i]


def point_weights(points, positions, rows, luminance, candela, d_floor):
    """Y·I/d² of every luminaire at every point (P, N) and the unit directions to them (3 arrays
    (P, N)), float32; ``candela(x, y, z)`` takes the luminaires' local directions (3 arrays
    (P, N)) and returns (P, N)."""
    f = np.float32
    w = [positions[None, :, k].astype(f) - points[:, None, k].astype(f) for k in range(3)]
    d2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    inv = 1.0 / np.sqrt(np.maximum(d2, f(1e-30)))
    w = [c * inv for c in w]
    r = rows.astype(f)
    local = [-(r[None, :, i, 0] * w[0] + r[None, :, i, 1] * w[1] + r[None, :, i, 2] * w[2]) for i in range(3)]
    floor = np.maximum(d_floor, 1e-8).astype(f)[None, :]
    value = luminance.astype(f)[None, :] * np.maximum(candela(*local), 0.0) / np.maximum(d2, floor)
    return value, w


def _bucket_weights(points, positions, rows, luminance, candela, d_floor):
    """The weights of every luminaire at points (…, 3) for each bucket: (BUCKETS, …, N), float32."""
    shape = points.shape[:-1]
    flat = points.reshape(-1, 3)
    out = np.empty((BUCKETS, len(flat), len(positions)), dtype=np.float32)
    chunk = max(1, min((1 << 19) // len(positions), -(-len(flat) // WORKERS)))

    def fill(start):
        value, w = point_weights(flat[start:start + chunk], positions, rows, luminance, candela, d_floor)
        out[:, start:start + chunk] = value[None] * bucket_factors(w)
    _in_parallel(fill, range(0, len(flat), chunk))
    return out.reshape((BUCKETS,) + shape + (len(positions),))


def _in_parallel(work, items):
    """``work(item)`` for every item on ``WORKERS`` threads (numpy lets go of the GIL in its
    loops: the grid's build is numpy on host arrays only, since it may run while Mitsuba
    records a kernel)."""
    items = list(items)
    if WORKERS == 1 or len(items) == 1:
        for item in items:
            work(item)
        return
    with ThreadPoolExecutor(WORKERS) as pool:
        list(pool.map(work, items))


def cell_weights(lo, size, dims, positions, rows, luminance, candela, d_floor):
    """The docstring's weights, (cells × BUCKETS, N): the largest of a cell's corners (a running
    maximum along x, then y, then z) and its centre."""
    corners, centres = _points(lo, size, dims)
    c = _bucket_weights(corners, positions, rows, luminance, candela, d_floor)
    c = np.maximum(c[:, :, :, 1:], c[:, :, :, :-1])
    c = np.maximum(c[:, :, 1:], c[:, :, :-1])
    c = np.maximum(c[:, 1:], c[:, :-1])
    c = np.maximum(c, _bucket_weights(centres, positions, rows, luminance, candela, d_floor))
    return np.moveaxis(c, 0, 3).reshape(-1, len(positions))         # rows: cell (x fastest) × bucket


def distributions(weights, top=TOP, near=NEAR):
    """From weights (R, N), per row: the ``near`` heaviest luminaires (chosen among by exact
    weight at the receiver), their cached share and the summed weight of all the others; the next heaviest up to
    ``top``, named in the alias table with what share is left (picked uniformly among all N):
    the table's masses and its dense pmf q (R, N), normalised without the leaders' share."""
    n_rows, n = weights.shape
    k_top, k = min(top, n), min(near, n)
    best = np.argpartition(-weights, k_top - 1, axis=1)[:, :k_top] if k_top < n else np.tile(np.arange(n), (n_rows, 1))
    picked = np.take_along_axis(weights, best, axis=1).astype(np.float64)
    order = np.argsort(-picked, axis=1, kind="stable")
    best, picked = np.take_along_axis(best, order, axis=1), np.take_along_axis(picked, order, axis=1)
    total = weights.sum(axis=1, keepdims=True, dtype=np.float64)
    share = np.where(total > 0, (1.0 - MIX) * picked / np.where(total > 0, total, 1.0), (1.0 - MIX) / k_top)
    alpha = share[:, :k].sum(axis=1)
    named, named_share = best[:, k:], share[:, k:] / (1.0 - alpha)[:, None]
    rest = np.maximum(1.0 - named_share.sum(axis=1), 0.0)
    pmf = np.repeat(rest[:, None] / n, n, axis=1)
    np.put_along_axis(pmf, named, np.take_along_axis(pmf, named, axis=1) + named_share, axis=1)
    others = np.maximum(total[:, 0] - picked[:, :k].sum(axis=1), 0.0)
    return best[:, :k], alpha, others, named, np.concatenate([named_share, rest[:, None]], axis=1), pmf


def alias_tables(pmf):
    """Walker alias tables of the rows of ``pmf`` (R, N), by Vose's construction run on all
    rows at once: (threshold, alias) per slot; a sample takes slot k = ⌊uN⌋ and keeps k where
    the fraction uN − k is below its threshold, else its alias."""
    n_rows, n = pmf.shape
    q = (pmf * (n / pmf.sum(axis=1, keepdims=True))).ravel()
    threshold = np.ones(n_rows * n)
    alias = np.tile(np.arange(n), n_rows)
    small = q.reshape(n_rows, n) < 1.0
    base = (np.arange(n_rows) * n)[:, None]
    order = (np.argsort(~small, axis=1, kind="stable") + base).ravel()   # each row's small entries first
    n_small = small.sum(axis=1)
    rows = np.arange(n_rows)
    next_small, next_large = rows * n, rows * n + n_small              # (flat positions in order)
    end_small, end = next_large.copy(), rows * n + n
    carried = np.full(n_rows, -1)            # a large entry that fell below 1, placed next
    for _ in range(n):
        live = np.nonzero(((carried >= 0) | (next_small < end_small)) & (next_large < end))[0]
        if not len(live):
            break
        c = carried[live]
        from_list = c < 0
        s = np.where(from_list, order[np.minimum(next_small[live], end[live] - 1)], c)
        next_small[live] += from_list
        g = order[next_large[live]]
        qs = q[s]
        threshold[s], alias[s] = qs, g - base[live, 0]
        q[g] -= 1.0 - qs
        fell = q[g] < 1.0
        carried[live] = np.where(fell, g, -1)
        next_large[live] += fell
    return threshold.reshape(n_rows, n), alias.reshape(n_rows, n)


def build(positions, rows, luminance, candela, d_floor=None, budget=BUDGET, leading=NEAR):
    """The grid's arrays (numpy) over N luminaires: positions (N, 3), frames' rows (N, 3, 3),
    Y (N), ``candela(x, y, z)`` (local directions, arrays (P, N)) → (P, N), the least distance² of
    each (N; 0 for points)."""
    positions = np.asarray(positions, dtype=np.float64)
    rows = np.asarray(rows, dtype=np.float64)
    n = len(positions)
    d_floor = np.zeros(n) if d_floor is None else np.asarray(d_floor, dtype=np.float64)
    lo, hi = region(positions, rows[:, 2, :])
    size, dims = layout(lo, hi, n, budget)
    weights = cell_weights(lo, size, dims, positions, rows, np.asarray(luminance, dtype=np.float64), candela,
                           d_floor)
    parts = [None] * WORKERS
    blocks = np.array_split(np.arange(len(weights)), WORKERS)

    def tables(k):
        near, alpha, others, best, masses, pmf = distributions(weights[blocks[k]], near=leading)
        parts[k] = (near, alpha, others, best, pmf) + alias_tables(masses)
    _in_parallel(tables, range(WORKERS))
    names = ("near", "alpha", "others", "best", "pmf", "threshold", "alias")
    types = (np.uint32, np.float32, np.float32, np.uint32, np.float32, np.float32, np.uint32)
    out = {key: np.concatenate(part).astype(kind) for key, kind, part in zip(names, types, zip(*parts))}
    return dict(out, lo=lo, size=size, dims=dims, count=n)


class LightGrid:
    """The Dr.Jit side: ``sample`` (a luminaire, its probability, a fresh uniform) and ``pdf``,
    each given ``weight(index)``, the exact selection weight at the receiver."""

    def __init__(self, arrays):
        # (host copies of what the tests read back; the alias tables live on the device only)
        self.numpy = {k: v for k, v in arrays.items() if k not in ("threshold", "alias", "best")}
        self.count = int(arrays["count"])
        self.top, self.near_count = int(arrays["best"].shape[1]), int(arrays["near"].shape[1])
        vec = lambda x: mi.Vector3f(*[mi.Float(float(c)) for c in x])        # noqa: E731
        self.lo, self.inv_size = vec(arrays["lo"]), vec(1.0 / arrays["size"])
        self.dims = mi.Vector3u(*[mi.UInt32(int(c)) for c in arrays["dims"]])
        self.threshold = mi.Float(arrays["threshold"].astype(np.float32).ravel())
        self.alias = mi.UInt32(arrays["alias"].astype(np.uint32).ravel())
        self.best = mi.UInt32(arrays["best"].astype(np.uint32).ravel())
        self.near = mi.UInt32(arrays["near"].astype(np.uint32).ravel())
        self.alpha = mi.Float(arrays["alpha"].astype(np.float32))
        self.others = mi.Float(arrays["others"].astype(np.float32))
        self.pmf = mi.Float(arrays["pmf"].astype(np.float32).ravel())
        # (a moved luminaire rebuilds the grid: opaque, so that compiles nothing)
        dr.make_opaque(self.lo, self.inv_size, self.dims)

    def row(self, p, n):
        x = (mi.Vector3f(p) - self.lo) * self.inv_size
        cell = mi.Vector3u(dr.clip(x, 0.0, mi.Vector3f(self.dims - 1)))
        index = (cell.z * self.dims.y + cell.y) * self.dims.x + cell.x
        n = mi.Vector3f(n)
        a = dr.abs(n)
        on_x, on_y = (a.x >= a.y) & (a.x >= a.z), a.y >= a.z
        axis = dr.select(on_x, mi.UInt32(0), dr.select(on_y, mi.UInt32(2), mi.UInt32(4)))
        negative = dr.select(on_x, n.x, dr.select(on_y, n.y, n.z)) < 0
        bucket = dr.select(dr.squared_norm(n) > 0, axis + dr.select(negative, mi.UInt32(1), mi.UInt32(0)),
                           mi.UInt32(BUCKETS - 1))
        return index * BUCKETS + bucket

    def _cached(self, row, u, active):
        """A luminaire from the row's cached distribution (alias table, then uniform for the
        rest) and u rescaled."""
        slots = self.top + 1
        x = u * slots
        slot = mi.UInt32(dr.minimum(x, slots - 1))
        f = x - mi.Float(slot)
        t = dr.gather(mi.Float, self.threshold, row * slots + slot, active)
        keep = f < t
        entry = dr.select(keep, slot, dr.gather(mi.UInt32, self.alias, row * slots + slot, active))
        v = _unit(dr.select(keep, f / dr.maximum(t, 1e-38), (f - t) / dr.maximum(1.0 - t, 1e-38)))
        named = entry < self.top
        y = v * self.count
        uniform = mi.UInt32(dr.minimum(y, self.count - 1))
        index = uniform
        if self.top:
            index = dr.select(named, dr.gather(mi.UInt32, self.best, row * self.top + entry, active & named), uniform)
        return index, dr.select(named, v, _unit(y - mi.Float(uniform)))

    def _leaders(self, row, weight, active):
        """The row's leading luminaires, their exact weights at the receiver, and α: their
        share, the larger of their exact weight against the cached weight of all the others and
        their cached share of the row (at most 1 − MIX; 0 where they give nothing here)."""
        k = self.near_count
        leaders = [dr.gather(mi.UInt32, self.near, row * k + j, active) for j in range(k)]
        w = [weight(i) for i in leaders]
        total = sum(w[1:], w[0])
        others = dr.gather(mi.Float, self.others, row, active)
        alpha = dr.maximum((1.0 - MIX) * total / dr.maximum(total + others, 1e-38),
                           dr.gather(mi.Float, self.alpha, row, active))
        return leaders, w, total, dr.select(total > 0, alpha, 0.0)

    @staticmethod
    def _share(leaders, w, total, index):
        """The share of ``index`` among the leaders (0 if it is not one)."""
        share = mi.Float(0.0)
        for i, wi in zip(leaders, w):
            share = dr.select(i == index, wi, share)
        return share / dr.maximum(total, 1e-38)

    def sample(self, p, n, u, weight, active=True):
        """A luminaire for receivers p (normals n) and uniforms u: (index, probability, u
        rescaled: a fresh uniform). With probability α(p), one of the row's leading luminaires
        by exact weight; else one from the cached distribution q:
        p(i) = α [i leading] w_i / Σ w + (1 − α) q(i)."""
        row = self.row(p, n)
        u = mi.Float(u)
        if not self.near_count:
            index, v = self._cached(row, u, active)
            return index, dr.gather(mi.Float, self.pmf, row * self.count + index, active), v
        leaders, w, total, alpha = self._leaders(row, weight, active)
        exact = u < alpha
        cached, v = self._cached(row, _unit((u - alpha) / dr.maximum(1.0 - alpha, 1e-38)), active)
        # the exact choice: the leader whose slice of [0, Σ w) holds u Σ w / α
        x = u / dr.maximum(alpha, 1e-38) * total
        chosen, start, width = leaders[-1], total - w[-1], w[-1]
        below, taken = mi.Float(0.0), mi.Bool(False)
        for i, wi in zip(leaders[:-1], w[:-1]):
            pick = ~taken & (x < below + wi)
            chosen, start, width = dr.select(pick, i, chosen), dr.select(pick, below, start), dr.select(pick, wi, width)
            taken |= pick
            below += wi
        v_exact = _unit((x - start) / dr.maximum(width, 1e-38))
        index = dr.select(exact, chosen, cached)
        q = dr.gather(mi.Float, self.pmf, row * self.count + index, active)
        prob = dr.fma(alpha, self._share(leaders, w, total, index), (1.0 - alpha) * q)
        return index, prob, dr.select(exact, v_exact, v)

    def pdf(self, p, n, index, weight, active=True):
        row = self.row(p, n)
        q = dr.gather(mi.Float, self.pmf, row * self.count + index, active)
        if not self.near_count:
            return q
        leaders, w, total, alpha = self._leaders(row, weight, active)
        return dr.fma(alpha, self._share(leaders, w, total, index), (1.0 - alpha) * q)


class CandelaTables:
    """``tabulate``d tables (one per file) as one Dr.Jit array, read by nearest texel as
    ``table_lookup`` reads them: the candela of the grid's exact weights (one gather, where the
    solid's own lookup costs a bilinear texture and its frame)."""

    def __init__(self, tables):
        self.size = int(tables[0].shape[0])
        self.values = mi.Float(np.concatenate([np.asarray(t, dtype=np.float32).ravel() for t in tables]))

    def evaluate(self, local, layer=None, active=True):
        local = mi.Vector3f(local)
        l1 = dr.abs(local.x) + dr.abs(local.y) + dr.abs(local.z)
        px, py = unit_to_octahedral((local.x, local.y, dr.select(l1 > 0, local.z, 1.0)))
        i = mi.UInt32(dr.clip((px + 1.0) * (0.5 * self.size), 0.0, self.size - 1))
        j = mi.UInt32(dr.clip((py + 1.0) * (0.5 * self.size), 0.0, self.size - 1))
        texel = j * self.size + i
        if layer is not None:
            texel += layer * (self.size * self.size)
        return dr.gather(mi.Float, self.values, texel, active)


def _unit(x):
    return dr.clip(x, 0.0, 0.99999994)
