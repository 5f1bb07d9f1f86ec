"""The reconstructed photometric solid and its evaluation (numpy float64, Dr.Jit float32).

``solid.evaluate(dirs)`` takes unit vectors in the luminaire frame (nadir +Z,
C = 0° at +X, C = 90° at −Y): an (N, 3) numpy array gives candela as a float64
numpy array; a Dr.Jit ``Array3f`` (any backend, e.g. ``mi.Vector3f``) gives a
Dr.Jit ``Float`` computed in float32 inside the caller's kernel.
"""

import math

import numpy as np

from . import sphere


def _is_drjit(x):
    if isinstance(x, np.ndarray):
        return False
    import drjit as dr
    return dr.is_array_v(x)


def _backend_types(d):
    """Float, UInt32, Array2f and Texture2f of the Dr.Jit backend that `d` lives on."""
    Float = type(d.x)
    module = _backend(Float)
    return Float, module.UInt32, module.Array2f, getattr(module, "Texture2f", None), module.TensorXf


def _backend(Float):
    """The Dr.Jit module (``drjit.llvm.ad``, ``drjit.cuda.ad``, …) a Float type belongs to."""
    return __import__(Float.__module__, fromlist=["Float"])


def _canonical_drjit(frame, d):
    """Dr.Jit direction d in a solid's canonical frame (``frame``: numpy 3×3, zeros skipped)."""
    comps = (d.x, d.y, d.z)
    return [sum(comps[k] * float(frame[k][j]) for k in range(3) if frame[k][j] != 0.0) for j in range(3)]


def _octahedral_texture(table, Texture2f, TensorXf):
    """A bilinear, edge-clamped texture of an (h, w) table or an (h, w, channels) one."""
    import drjit as dr
    table = table.astype(np.float32)
    h, w = table.shape[:2]
    return Texture2f(TensorXf(table.reshape(h, w, -1)), filter_mode=dr.FilterMode.Linear,
                     wrap_mode=dr.WrapMode.Clamp)


def _table_value(dr, tex, pos, active=True):
    """A baked table's bilinear value at ``pos``. Where the position carries gradients (a pose
    being differentiated), its derivative is the slope of the table across one texel centred on
    the position (two more lookups per axis) instead of the bilinear cell's own: that slope is
    constant across a cell and jumps at its edges, which left rotation gradients 1.5-6 % off
    (issue 25); the centred slope is continuous and follows the kernel solid's to second order
    in the texel size. The value stays the bilinear one: renders and their lux do not change."""
    if not dr.grad_enabled(pos):
        return tex.eval(pos, active)[0]
    p = dr.detach(pos)
    value = tex.eval(p, active)[0]
    hx, hy = 0.5 / tex.shape[1], 0.5 / tex.shape[0]
    Pos = type(pos)
    gx = (tex.eval(Pos(p.x + hx, p.y), active)[0] - tex.eval(Pos(p.x - hx, p.y), active)[0]) / (2.0 * hx)
    gy = (tex.eval(Pos(p.x, p.y + hy), active)[0] - tex.eval(Pos(p.x, p.y - hy), active)[0]) / (2.0 * hy)
    return value + gx * (pos.x - p.x) + gy * (pos.y - p.y)


def _gradient_textures(table, Texture2f, TensorXf):
    """One single-channel texture per component of an (h, w, 3) gradient table (a three-channel
    lookup inside ``prb``'s symbolic loop makes Dr.Jit 1.5 emit LLVM IR it cannot compile)."""
    return [_octahedral_texture(table[..., k], Texture2f, TensorXf) for k in range(3)]


def _cell(dr, UInt32, level, theta, phi):
    """Index of the (θ, φ) cell of a level's grid that holds the folded direction (θ, φ + π)."""
    a = dr.clip(UInt32(dr.floor(theta * (level["n_theta"] / math.pi))), 0, level["n_theta"] - 1)
    c = dr.clip(UInt32(dr.floor(phi * (level["n_phi"] / (2 * math.pi)))), 0, level["n_phi"] - 1)
    return a * level["n_phi"] + c


def _inv_norm(dr, u):
    """1/|u| of a Dr.Jit direction's components."""
    return dr.rsqrt(dr.fma(u[0], u[0], dr.fma(u[1], u[1], u[2] * u[2])))


def _in_cos_range(dr, u, lo, hi):
    """cos θ of the direction u within [lo, hi] (the measured range; numbers or per-lane arrays),
    without an arccosine."""
    cz = u[2] * _inv_norm(dr, u)
    return (cz >= lo - 1e-6) & (cz <= hi + 1e-6)


def _cos_inside(dr, cz, lo, hi):
    """cos θ = cz within the range [lo, hi] (numbers: one comparison for a range from the nadir)."""
    return cz >= lo - 1e-6 if hi >= 1.0 else (cz >= lo - 1e-6) & (cz <= hi + 1e-6)


class _Stack:
    """(θ, φ) cell lists of one level for the Dr.Jit evaluation, built in numpy."""

    def __init__(self, domain, level, max_rows=256):
        alpha = level.alpha
        entries, owner = domain.images(level.centres)
        weight = level.weight[owner]
        keep = weight != 0.0
        for axis, sign in domain.mirrors:   # images farther than α from the domain are never reached
            keep &= sign * entries[:, axis] >= -math.sin(alpha) - 1e-9
        entries, weight = entries[keep], weight[keep]
        self.n_theta = int(np.clip(math.ceil(np.pi / (0.75 * alpha)), 1, max_rows))
        self.n_phi = 1 if domain.rotational else int(min(2 * self.n_theta, 2 * max_rows))
        self.entries, self.weight = entries, weight
        self.inv_2omp = 1.0 / (2.0 * level.omp)
        self.offsets, self.lists = self._cells(entries, alpha)

    def _cells(self, entries, alpha):
        nt, nph = self.n_theta, self.n_phi
        dth, dph = np.pi / nt, 2 * np.pi / nph
        theta, phi = sphere.angles(entries)
        pad = 1e-6
        a0 = np.clip(np.floor((theta - alpha - pad) / dth), 0, nt - 1).astype(np.int64)
        a1 = np.clip(np.floor((theta + alpha + pad) / dth), 0, nt - 1).astype(np.int64)
        polar = (theta - alpha <= pad) | (theta + alpha >= np.pi - pad) | (nph == 1)
        st = np.maximum(np.sin(theta), 1e-300)
        half = np.where(polar, np.pi, np.arcsin(np.clip(math.sin(alpha) / st, 0.0, 1.0)) + pad)
        b0 = np.floor((phi - half + np.pi) / dph).astype(np.int64)
        b1 = np.floor((phi + half + np.pi) / dph).astype(np.int64)
        b0 = np.where(polar, 0, b0)
        b1 = np.where(polar, nph - 1, np.minimum(b1, b0 + nph - 1))
        rows, cols = a1 - a0 + 1, b1 - b0 + 1
        count = rows * cols
        e = np.repeat(np.arange(len(entries)), count)
        k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
        a = a0[e] + k // cols[e]
        b = np.mod(b0[e] + k % cols[e], nph)
        cell = a * nph + b
        order = np.lexsort((e, cell))
        cell, e = cell[order], e[order]
        offsets = np.searchsorted(cell, np.arange(nt * nph + 1)).astype(np.uint32)
        return offsets, e.astype(np.uint32)


class Solid:
    """A reconstructed photometric solid (kernel sum); see ``photometry.reconstruction``."""

    mode = "kernel"

    def __init__(self, model, domain, levels, method, fit_time, nodes, node_values):
        self.model, self.domain, self.levels = model, domain, levels
        self.method, self.fit_time = method, fit_time
        self.nodes, self.node_values = nodes, node_values
        self.frame = model.frame
        self._device = {}

    # -- numpy -------------------------------------------------------------
    def kernel_sum(self, u_folded):
        """The raw kernel sum (before clamping) at folded canonical unit vectors."""
        return sphere.evaluate_levels(self.domain, self.levels, u_folded)

    def evaluate_canonical(self, u):
        u = np.asarray(u, dtype=np.float64)
        value = np.maximum(self.kernel_sum(self.domain.fold(u)), 0.0)
        return np.where(self.domain.covered(u), value, 0.0)

    def evaluate(self, dirs):
        """Candela for unit vectors in the luminaire frame (numpy (N, 3) or Dr.Jit Array3f)."""
        if _is_drjit(dirs):
            return self.evaluate_drjit(dirs)
        d = np.asarray(dirs, dtype=np.float64)
        return self.evaluate_canonical(d @ self.frame)

    def flux(self):
        """Luminous flux (lm) of the solid: the kernel sum over the measured range
        (exact) plus what clamping its negative dips at zero adds (estimated on the
        fit's 1° watch lattice)."""
        raw = float(sum(lv.flux_coef @ lv.weight for lv in self.levels))
        return raw + (self.levels[-1].stats.get("clamp_flux_lm", 0.0) if self.levels else 0.0)

    @property
    def kernels(self):
        return int(sum(len(lv.weight) for lv in self.levels))

    @property
    def nbytes(self):
        """Memory of the hierarchy: per kernel a lattice index (int32) and a weight
        (float32); per level its support and lattice size (the centres are implicit)."""
        return 8 * self.kernels + 16 * len(self.levels)

    @property
    def device_nbytes(self):
        """Memory of the evaluation buffers (explicit centres and cell lists)."""
        total = 0
        for st in self._stacks():
            total += 16 * len(st.weight) + 4 * (len(st.offsets) + len(st.lists))
        return total

    def stats(self):
        return [dict(lv.stats) for lv in self.levels]

    def info(self, n_random=100_000, seed=0):
        """What the reconstruction achieved (``photometric info --solid``); see ``solid_info``."""
        return solid_info(self, n_random, seed)

    # -- Dr.Jit --------------------------------------------------------------
    def _stacks(self):
        if not hasattr(self, "_stack_cache"):
            stacks = [_Stack(self.domain, lv) for lv in self.levels if len(lv.weight)]
            self._stack_cache = [st for st in stacks if len(st.weight) and len(st.lists)]
        return self._stack_cache

    def _merged_buffers(self, Float, UInt32):
        """(per level its cell grid and where its cells start in the merged offsets, the merged
        arrays: every level's entries, weights, cell offsets and lists, one after another)."""
        key = Float
        if key not in self._device:
            bufs, xyz, w, offsets, lists, inv = [], [], [], [], [], []
            n_entries = n_lists = n_cells = 0
            for st in self._stacks():
                bufs.append(dict(n_theta=st.n_theta, n_phi=st.n_phi, cell_base=n_cells))
                xyz.append(st.entries)
                w.append(st.weight)
                offsets.append(st.offsets[:-1].astype(np.int64) + n_lists)
                lists.append(st.lists.astype(np.int64) + n_entries)
                inv.append(st.inv_2omp)
                n_entries += len(st.weight)
                n_lists += len(st.lists)
                n_cells += len(st.offsets) - 1
            merged = {}
            if bufs:
                c = np.concatenate(xyz).astype(np.float32)
                merged = dict(x=Float(c[:, 0]), y=Float(c[:, 1]), z=Float(c[:, 2]),
                              w=Float(np.concatenate(w).astype(np.float32)),
                              offsets=UInt32(np.concatenate(offsets + [[n_lists]]).astype(np.uint32)),
                              lists=UInt32(np.concatenate(lists).astype(np.uint32)),
                              inv_2omp=Float(np.array(inv, dtype=np.float32)))
            self._device[key] = (bufs, merged)
        return self._device[key]

    def _to_canonical_drjit(self, d):
        return _canonical_drjit(self.frame, d)

    def _covered_drjit(self, dr, u, Float):
        theta = dr.atan2(dr.sqrt(dr.fma(u[0], u[0], u[1] * u[1])), u[2])
        dom = self.domain
        ok = (theta >= dom.theta0 - 1e-6) & (theta <= dom.theta1 + 1e-6)
        if not dom.full_azimuth:
            phi = dr.atan2(u[1], u[0])
            ok &= (phi >= dom.phi0 - 1e-6) & (phi <= dom.phi1 + 1e-6)
        return ok

    def _fold_drjit(self, dr, u, Float):
        dom = self.domain
        if dom.rotational:
            return [dr.sqrt(dr.fma(u[0], u[0], u[1] * u[1])), Float(0.0), u[2]]
        u = list(u)
        for axis, sign in dom.mirrors:
            u[axis] = dr.abs(u[axis]) if sign > 0 else -dr.abs(u[axis])
        return u

    def evaluate_drjit(self, d, active=True, force_covered=False):
        import drjit as dr
        Float, UInt32, *_ = _backend_types(d)
        # Scale by the largest component before normalising: |d|² of a tiny vector would
        # underflow in float32 (a zero vector gives zero intensity, not NaN).
        big = dr.maximum(dr.maximum(dr.abs(d.x), dr.abs(d.y)), dr.abs(d.z))
        d = d * dr.select(big > 0, dr.rcp(big), 0.0)
        d = d * dr.select(big > 0, dr.rsqrt(dr.squared_norm(d)), 0.0)
        u = self._to_canonical_drjit(d)
        covered = dr.full(dr.mask_t(Float), True, dr.width(d)) if force_covered else self._covered_drjit(dr, u, Float)
        f = self._fold_drjit(dr, u, Float)
        theta = dr.atan2(dr.sqrt(dr.fma(f[0], f[0], f[1] * f[1])), f[2])
        phi = dr.atan2(f[1], f[0]) + math.pi
        if dr.grad_enabled(d):
            total = self._sum_levels(dr, Float, UInt32, f, theta, phi, covered)
        else:
            total = Float(0.0)
            for b in self._level_buffers(Float, UInt32):
                cell = _cell(dr, UInt32, b, theta, phi)
                start = dr.gather(UInt32, b["offsets"], cell, covered)
                end = dr.gather(UInt32, b["offsets"], cell + 1, covered)
                total = total + self._sum_cell(dr, Float, UInt32, b, f, start, end)
        return dr.select(covered, dr.maximum(total, 0.0), 0.0)

    def _level_buffers(self, Float, UInt32):
        """Per level its entries, weights, cell offsets and lists as Dr.Jit arrays (the primal
        evaluation walks each level in its own loop: measured 4.7× faster than one loop over all
        levels, whose body must find the level of each step)."""
        key = ("levels", Float)
        if key not in self._device:
            bufs = []
            for st in self._stacks():
                c = st.entries.astype(np.float32)
                bufs.append(dict(
                    x=Float(c[:, 0]), y=Float(c[:, 1]), z=Float(c[:, 2]), w=Float(st.weight.astype(np.float32)),
                    offsets=UInt32(st.offsets), lists=UInt32(st.lists), n_theta=st.n_theta, n_phi=st.n_phi,
                    inv_2omp=float(st.inv_2omp)))
            self._device[key] = bufs
        return self._device[key]

    @staticmethod
    def _sum_cell(dr, Float, UInt32, b, f, start, end):
        fx, fy, fz = f
        inv = b["inv_2omp"]

        def cond(i, acc):
            return i < end

        def body(i, acc):
            e = dr.gather(UInt32, b["lists"], i)
            dx = fx - dr.gather(Float, b["x"], e)
            dy = fy - dr.gather(Float, b["y"], e)
            dz = fz - dr.gather(Float, b["z"], e)
            s = 1.0 - dr.fma(dx, dx, dr.fma(dy, dy, dz * dz)) * inv
            s = dr.maximum(s, 0.0)
            return i + 1, dr.fma(dr.gather(Float, b["w"], e), s * s, acc)

        _, total = dr.while_loop(state=(UInt32(start), Float(0.0)), cond=cond, body=body, labels=("i", "acc"))
        return total

    def _sum_levels(self, dr, Float, UInt32, f, theta, phi, active):
        """The kernel sum at folded direction f, differentiably: each level's (θ, φ) cell lists
        give a range of entries, and one symbolic loop walks the ranges of all levels in turn (one
        loop, not one per level: a differentiated evaluation compiles one loop body and its
        reverse, not nine; 40 s → 29 s for the pose-gradient tests of tests/test_plugin_native)."""
        bufs, m = self._merged_buffers(Float, UInt32)
        if not bufs:
            return Float(0.0)
        starts, ends, total = [], [], UInt32(0)
        for b in bufs:
            cell = _cell(dr, UInt32, b, theta, phi) + b["cell_base"]
            start = dr.gather(UInt32, m["offsets"], cell, active)
            starts.append(start)
            total = total + (dr.gather(UInt32, m["offsets"], cell + 1, active) - start)
            ends.append(total)
        fx, fy, fz = f

        def cond(j, acc):
            return j < total

        def body(j, acc):
            # the level whose range holds j, and the entry's place in it
            index = starts[-1] + (j - ends[-2]) if len(ends) > 1 else starts[0] + j
            level = UInt32(len(ends) - 1)
            for k in range(len(ends) - 2, -1, -1):
                inside = j < ends[k]
                before = ends[k - 1] if k > 0 else UInt32(0)
                index = dr.select(inside, starts[k] + (j - before), index)
                level = dr.select(inside, UInt32(k), level)
            e = dr.gather(UInt32, m["lists"], index)
            dx = fx - dr.gather(Float, m["x"], e)
            dy = fy - dr.gather(Float, m["y"], e)
            dz = fz - dr.gather(Float, m["z"], e)
            s = 1.0 - dr.fma(dx, dx, dr.fma(dy, dy, dz * dz)) * dr.gather(Float, m["inv_2omp"], level)
            s = dr.maximum(s, 0.0)
            return j + 1, dr.fma(dr.gather(Float, m["w"], e), s * s, acc)

        # A sum of independent terms: -1 is Dr.Jit's sum-style path for reverse-mode derivatives
        # (gradients with respect to the direction, i.e. a luminaire's aim, in kernel mode).
        _, out = dr.while_loop(state=(UInt32(0), Float(0.0)), cond=cond, body=body, labels=("j", "acc"),
                               max_iterations=-1)
        return out

    # -- baking --------------------------------------------------------------
    def baked(self, resolution="auto"):
        """A table of this solid; ``"auto"`` picks a step of a third of the finest support
        (between 0.1° and 1°), else (n_theta, n_phi) nodes."""
        if resolution == "auto":
            finest = min((math.degrees(lv.alpha) for lv in self.levels), default=3.0)
            step = min(max(finest / 3.0, 0.25), 1.0)
            n_theta = int(math.ceil(180.0 / step)) + 1
            resolution = (n_theta, 2 * n_theta - 1)
        return BakedSolid(self, resolution)


def evaluate_many(solid, dirs):
    """The solid at (N, 3) luminaire-frame directions as float64 numpy, through Dr.Jit (its
    float32 evaluation, in chunks) where available, else the float64 numpy path."""
    try:
        from drjit.auto.ad import Array3f
    except ImportError:  # pragma: no cover
        return solid.evaluate(dirs)
    d = np.asarray(dirs, dtype=np.float32)
    out = np.empty(len(d))
    for start in range(0, len(d), 1 << 22):
        c = d[start:start + (1 << 22)]
        out[start:start + len(c)] = np.array(solid.evaluate(Array3f(c[:, 0], c[:, 1], c[:, 2])))
    return out


def solid_info(solid, n_random=100_000, seed=0):
    """Measured quality of a reconstructed solid against its file, all relative to the file's
    peak candela: the largest error at the measured directions; the deviation from the
    bilinear (pre-interpolated) model at ``n_random`` uniformly random covered directions
    (max, 99th percentile, median); the flux of the evaluated (clamped) solid integrated
    numerically against the zonal flux; the overshoot (largest value over the file's peak);
    kernels, bytes and fit time."""
    model = solid.model
    peak = max(model.max_candela, 1e-300)
    th, ph = np.meshgrid(model.theta_deg, model.phi_deg)
    nodes = model.canonical_to_local(th, ph).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(int(n_random * 1.2) + 16, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d[solid.domain.covered(d @ model.frame)][:n_random]
    quad, weight = model.quadrature(rotational=solid.domain.rotational and solid.mode == "kernel")
    # one evaluation of all three sets: each call of a kernel solid traces and compiles its sum
    values = evaluate_many(solid, np.concatenate([nodes, d, quad]))
    at_nodes, value, at_quad = np.split(values, [len(nodes), len(nodes) + len(d)])
    measured = np.abs(at_nodes - model.candela.reshape(-1)) / peak
    deviation = np.abs(value - model.evaluate(d)) / peak
    flux = float(at_quad @ weight)
    zonal = model.flux()
    base = getattr(solid, "solid", solid)
    return {
        "method": solid.method, "mode": solid.mode,
        "finite_non_negative": bool(np.all(np.isfinite(values)) and values.min(initial=0.0) >= 0.0),
        "symmetry_fitted": base.domain.symmetry,
        "max_error_measured": float(measured.max()) if measured.size else 0.0,
        "model_deviation": {"max": float(deviation.max()) if deviation.size else 0.0,
                            "p99": float(np.percentile(deviation, 99)) if deviation.size else 0.0,
                            "median": float(np.median(deviation)) if deviation.size else 0.0,
                            "directions": int(len(d))},
        "flux_lm": flux, "flux_zonal_lm": zonal,
        "flux_error": flux / zonal - 1.0 if zonal > 0 else 0.0,
        "overshoot": float(max(value.max(initial=0.0), at_quad.max(initial=0.0)) / peak),
        "kernels": base.kernels, "bytes": solid.nbytes, "fit_time_s": solid.fit_time,
    }


def octahedral_to_unit(px, py):
    """Unit vectors of octahedral-map points (px, py) ∈ [−1, 1]² (numpy)."""
    px, py = np.asarray(px, dtype=np.float64), np.asarray(py, dtype=np.float64)
    z = 1.0 - np.abs(px) - np.abs(py)
    lower = z < 0
    x = np.where(lower, (1.0 - np.abs(py)) * np.where(px >= 0, 1.0, -1.0), px)
    y = np.where(lower, (1.0 - np.abs(px)) * np.where(py >= 0, 1.0, -1.0), py)
    d = np.stack([x, y, z], -1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def unit_to_octahedral(u):
    """Octahedral-map point of directions u (any length, numpy or Dr.Jit components)."""
    x, y, z = u
    if isinstance(x, np.ndarray):
        l1 = np.abs(x) + np.abs(y) + np.abs(z)
        px, py = x / l1, y / l1
        sx, sy = np.where(px >= 0, 1.0, -1.0), np.where(py >= 0, 1.0, -1.0)
        return (np.where(z < 0, (1.0 - np.abs(py)) * sx, px), np.where(z < 0, (1.0 - np.abs(px)) * sy, py))
    import drjit as dr
    inv = dr.rcp(dr.abs(x) + dr.abs(y) + dr.abs(z))
    px, py = x * inv, y * inv
    lower = z < 0
    return (dr.select(lower, dr.copysign(1.0 - dr.abs(py), px), px),
            dr.select(lower, dr.copysign(1.0 - dr.abs(px), py), py))


def _bake_values(solid, u):
    """The clamped kernel sum at canonical directions u (inside the measured range), evaluated
    with Dr.Jit (float32, the table's precision) on whichever backend is available."""
    try:
        from drjit.auto.ad import Array3f
    except ImportError:  # pragma: no cover - Dr.Jit without the auto module
        return np.maximum(solid.kernel_sum(solid.domain.fold(u)), 0.0)
    d = (u @ solid.frame.T).astype(np.float32)
    out = np.empty(len(d))
    for start in range(0, len(d), 1 << 20):
        chunk = d[start:start + (1 << 20)]
        # Nodes sit on the range's edge or inside it; evaluate them as covered.
        out[start:start + len(chunk)] = np.array(solid.evaluate_drjit(Array3f(chunk[:, 0], chunk[:, 1], chunk[:, 2]),
                                                                       force_covered=True))
    return out


def _bake_gradients(solid, u):
    """The tangential gradient ∇I (cd per radian, in the luminaire frame) of the clamped kernel
    sum at canonical directions u, by Dr.Jit's reverse mode (each lane's value depends on its
    own direction only, so one backward pass of the sum gives every lane's gradient); (N, 3)."""
    import drjit as dr
    try:
        from drjit.auto.ad import Array3f
    except ImportError:  # pragma: no cover
        return np.zeros((len(u), 3))
    d = (u @ solid.frame.T).astype(np.float32)
    out = np.empty((len(d), 3))
    for start in range(0, len(d), 1 << 19):
        chunk = d[start:start + (1 << 19)]
        x = Array3f(chunk[:, 0], chunk[:, 1], chunk[:, 2])
        dr.enable_grad(x)
        dr.backward(dr.sum(solid.evaluate_drjit(x, force_covered=True)), flags=dr.ADFlag.Default | dr.ADFlag.AllowNoGrad)
        out[start:start + len(chunk)] = np.array(dr.grad(x)).T
    return out


def _gradient_value(dr, value, d, grad):
    """``value`` whose derivative with respect to the direction ``d`` (any length) is the
    baked tangential gradient ``grad`` (detached): the gradient of a bilinear table of values
    is its cells' constant slopes, which jump at the cell edges and left rotation gradients
    1.5-20 % off on narrow beams (issue 25); a table of the kernel sum's own gradient,
    interpolated, follows it to second order in the texel size."""
    n = d * dr.rsqrt(dr.squared_norm(d))
    dn = n - dr.detach(n)
    return value + dr.fma(grad[0], dn[0], dr.fma(grad[1], dn[1], grad[2] * dn[2]))


def stack_octahedral(solids, budget=1 << 24):
    """The octahedral tables of baked solids in one texture (``StackedOctahedral``), so that
    luminaires of several files are read with one lookup; None when a solid has no octahedral
    table, the solids' frames differ, or the stack would exceed ``budget`` values."""
    frames = [s.frame for s in solids if s is not None]
    if any(s is not None and getattr(s, "octahedral", None) is None for s in solids):
        return None
    if frames and any(not np.array_equal(f, frames[0]) for f in frames):
        return None
    width = max([2] + [s.octahedral.shape[0] for s in solids if s is not None])
    if len(solids) * (width + 2) * width > budget:
        return None
    return StackedOctahedral(solids, frames[0] if frames else np.eye(3))


class StackedOctahedral:
    """Layer k holds solid k's m_k × m_k octahedral table in rows k·(M + 2) + 1 … k·(M + 2) + m_k
    of an M-wide table (M the largest m_k), framed by copies of its edge rows and columns, so that
    a bilinear lookup at the mapped coordinate equals the solid's own clamped lookup
    (``BakedSolid``). ``None`` (isotropic) is a layer of ones. All solids share ``frame``."""

    def __init__(self, solids, frame):
        self.frame = frame
        self.solids = solids
        self.grad_table = None
        tables = [np.ones((2, 2)) if s is None else s.octahedral for s in solids]
        self.table = self._stack(tables)
        params = {"x_scale": [], "y_offset": [], "y_scale": [], "cos_lo": [], "cos_hi": []}
        height = float(self.table.shape[0])
        width, rows = self.table.shape[1], self.table.shape[1] + 2
        for k, (s, t) in enumerate(zip(solids, tables)):
            m = t.shape[0]
            params["x_scale"].append(m / width)
            params["y_offset"].append((k * rows + 1) / height)
            params["y_scale"].append(m / height)
            full = s is None or (s.domain.theta0 <= 0.0 and s.domain.theta1 >= math.pi)
            lo, hi = (-2.0, 2.0) if full else s.cos_range       # ±2: no range test
            params["cos_lo"].append(lo)
            params["cos_hi"].append(hi)
        self.params = {k: np.array(v, dtype=np.float32) for k, v in params.items()}
        self._device = {}

    @staticmethod
    def _stack(tables):
        width = max(t.shape[0] for t in tables)
        rows = width + 2
        out = np.empty((len(tables) * rows, width) + tables[0].shape[2:], dtype=np.float32)
        for k, t in enumerate(tables):
            m = t.shape[0]
            pad = ((1, rows - 1 - m), (0, width - m)) + ((0, 0),) * (t.ndim - 2)
            out[k * rows:(k + 1) * rows] = np.pad(t, pad, mode="edge")
        return out

    def prepare_gradients(self):
        """Bake (once) and stack the solids' gradient tables, which lookups inside symbolic loops
        differentiate (``BakedSolid.prepare_gradients``); call it outside any symbolic region."""
        if self.grad_table is None:
            grads = [np.zeros((2, 2, 3), dtype=np.float32) if s is None else s.prepare_gradients()
                     for s in self.solids]
            self.grad_table = self._stack(grads)

    def evaluate_drjit(self, d, layer, active=True):
        """Candela of solid ``layer`` (a Dr.Jit UInt32 per lane) toward luminaire-frame d."""
        import drjit as dr
        Float, UInt32, Array2f, Texture2f, TensorXf = _backend_types(d)
        if Float not in self._device:
            self._device[Float] = (_octahedral_texture(self.table, Texture2f, TensorXf),
                                   {k: Float(v) for k, v in self.params.items()})
        tex, params = self._device[Float]

        def get(key):
            return dr.gather(Float, params[key], layer, active)
        # With gradients and a prepared gradient table the lookup position is detached and the
        # table gives the derivative; unprepared, the derivative is the table's cell slopes.
        exact = dr.grad_enabled(d) and self.grad_table is not None
        u = _canonical_drjit(self.frame, dr.detach(d) if exact else d)
        px, py = unit_to_octahedral(u)
        pos = Array2f(dr.fma(px, 0.5, 0.5) * get("x_scale"), dr.fma(dr.fma(py, 0.5, 0.5), get("y_scale"), get("y_offset")))
        value = tex.eval(pos, active)[0]
        if exact:
            key = ("gradient", Float)
            if key not in self._device:
                self._device[key] = _gradient_textures(self.grad_table, Texture2f, TensorXf)
            value = _gradient_value(dr, value, d, [t.eval(pos, active)[0] for t in self._device[key]])
        return dr.select(_in_cos_range(dr, u, get("cos_lo"), get("cos_hi")), value, 0.0)


class BakedSolid:
    """The kernel solid sampled on a (θ, φ) table, evaluated bilinearly (one texture lookup)."""

    mode = "baked"

    def __init__(self, solid, resolution, tables=None):
        self.solid = solid
        self.model, self.domain, self.frame = solid.model, solid.domain, solid.frame
        self.method, self.levels = solid.method, solid.levels
        self.n_theta, self.n_phi = int(resolution[0]), int(resolution[1])
        if self.n_theta < 2 or self.n_phi < 2:
            raise ValueError(f"baked resolution must be at least (2, 2), got {resolution}")
        self.fit_time = solid.fit_time
        self._device = {}
        if tables is not None:            # from the reconstruction cache: no bake
            (self.table, self.octahedral, self.meridian), self.octahedral_grad = tables, None
            dom = self.domain
            self.cos_range = (math.cos(dom.theta1), math.cos(dom.theta0))
            return
        th = np.linspace(0.0, np.pi, self.n_theta)
        ph = np.linspace(-np.pi, np.pi, self.n_phi)
        T, P = np.meshgrid(th, ph, indexing="ij")
        dom = self.domain
        # Nodes outside the measured range take the value at its edge, so the
        # bilinear blend inside the range never mixes in the zero outside it.
        Tc = np.clip(T, dom.theta0, dom.theta1)
        Pc = P if dom.full_azimuth else np.clip(P, dom.phi0, dom.phi1)
        u = sphere.unit(Tc, Pc).reshape(-1, 3)
        table = _bake_values(solid, u).reshape(self.n_theta, self.n_phi)
        self.table = table
        # Full-azimuth solids are also baked on an octahedral map, which Dr.Jit reads without
        # the two arctangents of (θ, φ) (measured: the lookup is most of a point light's cost).
        self.octahedral = self.octahedral_grad = None
        self.cos_range = (math.cos(dom.theta1), math.cos(dom.theta0))
        if dom.full_azimuth:
            # Twice the nodes a side (as fine as the (θ, φ) table everywhere), and an odd count:
            # the map folds |x| and |y| (kinks along the C0-C180 and C90-C270 planes, where files
            # are measured), which then lie on node lines, not inside cells, where a bilinear
            # blend across the fold left a dip of 0.5 % and a derivative 10-18 % off.
            m = 2 * self.n_theta + 1
            self.octahedral = _bake_values(solid, self._octahedral_directions(m)).reshape(m, m)
        # A rotationally symmetric solid is a function of γ alone: baked on one meridian, it is
        # read with one coordinate (a third of the octahedral lookup's traced operations, and
        # finer than its cells) wherever no pose gradient is prepared.
        self.meridian = _bake_values(solid, self._meridian_directions()) if dom.rotational else None

    def _meridian_directions(self):
        """Canonical directions of the meridian's nodes: uniform in s = sin(γ/2) (γ steps of 2/n
        at the nadir, 2.8/n at the horizon: a kink at the nadir is resolved), at least 8193 and a
        step in γ at the horizon of at most a sixth of the (θ, φ) table's, θ clipped to the
        measured range."""
        step = math.pi / (self.n_theta - 1)
        n = max(8192, math.ceil(6.0 * 2.0 * math.sqrt(2.0) / step)) + 1
        th = np.clip(2.0 * np.arcsin(np.linspace(0.0, 1.0, n)), self.domain.theta0, self.domain.theta1)
        return sphere.unit(th, np.zeros(n))

    def _octahedral_directions(self, m):
        """Canonical directions of an m × m octahedral table's nodes, θ clipped to the measured range."""
        t = (np.arange(m) + 0.5) / m * 2.0 - 1.0
        PX, PY = np.meshgrid(t, t, indexing="xy")          # rows: y, columns: x
        d = octahedral_to_unit(PX.ravel(), PY.ravel())
        th = np.clip(np.arccos(np.clip(d[:, 2], -1.0, 1.0)), self.domain.theta0, self.domain.theta1)
        return sphere.unit(th, np.arctan2(d[:, 1], d[:, 0]))

    def prepare_gradients(self):
        """The octahedral table of the kernel sum's tangential gradient (m × m × 3, float32),
        baked at first call (about 3 s for the finest tables, so only for a pose that is being
        differentiated: the plugins call it when their to_world carries gradients, outside any
        symbolic region). Lookups inside symbolic loops (``prb``) differentiate through it."""
        if self.octahedral is not None and self.octahedral_grad is None:
            m = self.octahedral.shape[0]
            self.octahedral_grad = _bake_gradients(self.solid, self._octahedral_directions(m)).reshape(m, m, 3) \
                .astype(np.float32)
        return self.octahedral_grad

    def flux(self):
        return self.solid.flux()

    @property
    def nbytes(self):
        grad = 0 if self.octahedral_grad is None else self.octahedral_grad.size
        return 4 * (self.table.size + sum(0 if t is None else t.size for t in (self.octahedral, self.meridian)) + grad)

    @property
    def device_nbytes(self):
        table = self.table.size if self.octahedral is None else self.octahedral.size
        return 4 * (table + (0 if self.meridian is None else self.meridian.size))

    def stats(self):
        return self.solid.stats()

    def info(self, n_random=100_000, seed=0):
        return solid_info(self, n_random, seed)

    @property
    def kernels(self):
        return self.solid.kernels

    def evaluate(self, dirs):
        if _is_drjit(dirs):
            return self.evaluate_drjit(dirs)
        if self.meridian is not None:
            return self._evaluate_meridian(np.asarray(dirs, dtype=np.float64) @ self.frame)
        if self.octahedral is not None:
            return self._evaluate_octahedral(np.asarray(dirs, dtype=np.float64) @ self.frame)
        u = np.asarray(dirs, dtype=np.float64) @ self.frame
        theta, phi = sphere.angles(u)
        x = np.clip((phi + np.pi) / (2 * np.pi) * (self.n_phi - 1), 0, self.n_phi - 1)
        y = np.clip(theta / np.pi * (self.n_theta - 1), 0, self.n_theta - 1)
        i0 = np.minimum(np.floor(x).astype(int), self.n_phi - 2)
        j0 = np.minimum(np.floor(y).astype(int), self.n_theta - 2)
        fx, fy = x - i0, y - j0
        t = self.table
        v = ((1 - fy) * ((1 - fx) * t[j0, i0] + fx * t[j0, i0 + 1])
             + fy * ((1 - fx) * t[j0 + 1, i0] + fx * t[j0 + 1, i0 + 1]))
        return np.where(self.domain.covered(u), v, 0.0)

    def _evaluate_meridian(self, u):
        """Linear lookup in sin(γ/2) on the meridian (numpy), the same arithmetic as the Dr.Jit texture."""
        n = len(self.meridian)
        w = u / np.linalg.norm(u, axis=-1, keepdims=True)
        x = np.minimum(0.5 * np.linalg.norm(w - [0.0, 0.0, 1.0], axis=-1), 1.0) * (n - 1)
        i0 = np.minimum(np.floor(x).astype(int), n - 2)
        f = x - i0
        v = (1 - f) * self.meridian[i0] + f * self.meridian[i0 + 1]
        return np.where(self.domain.covered(u), v, 0.0)

    def _meridian_drjit(self, u, inv_norm):
        """The meridian's value at canonical direction ``u`` (any length but zero, 1/|u| given):
        texel i is node i, so s = sin(γ/2) sits at (s (n − 1) + 0.5)/n. s is half the chord from
        the nadir to the unit direction, which does not cancel near the nadir as √((1 − cos γ)/2)
        does in float32."""
        import drjit as dr
        Float = type(u[2])
        key = ("meridian", Float)
        if key not in self._device:
            module = _backend(Float)
            data = module.TensorXf(self.meridian.astype(np.float32).reshape(-1, 1))
            self._device[key] = (module.Texture1f(data, filter_mode=dr.FilterMode.Linear, wrap_mode=dr.WrapMode.Clamp),
                                 module.Array1f)
        texture, Array1f = self._device[key]
        n = len(self.meridian)
        x, y, t = u[0] * inv_norm, u[1] * inv_norm, u[2] * inv_norm
        chord = dr.sqrt(dr.fma(x, x, dr.fma(y, y, dr.square(t - 1.0))))
        value = texture.eval(Array1f(dr.fma(chord, 0.5 * (n - 1) / n, 0.5 / n)))[0]
        lo, hi = self.cos_range
        return value if lo <= -1.0 and hi >= 1.0 else dr.select(_cos_inside(dr, t, lo, hi), value, 0.0)

    def _evaluate_octahedral(self, u):
        """Bilinear octahedral lookup (numpy), the same arithmetic as the Dr.Jit texture."""
        m = self.octahedral.shape[0]
        px, py = unit_to_octahedral((u[..., 0], u[..., 1], u[..., 2]))
        x = np.clip((px + 1.0) * 0.5 * m - 0.5, 0, m - 1)
        y = np.clip((py + 1.0) * 0.5 * m - 0.5, 0, m - 1)
        i0 = np.minimum(np.floor(x).astype(int), m - 2)
        j0 = np.minimum(np.floor(y).astype(int), m - 2)
        fx, fy = x - i0, y - j0
        t = self.octahedral
        v = ((1 - fy) * ((1 - fx) * t[j0, i0] + fx * t[j0, i0 + 1])
             + fy * ((1 - fx) * t[j0 + 1, i0] + fx * t[j0 + 1, i0 + 1]))
        return np.where(self.domain.covered(u), v, 0.0)

    def _evaluate_octahedral_drjit(self, d, active):
        import drjit as dr
        Float, UInt32, Array2f, Texture2f, TensorXf = _backend_types(d)
        key = ("octahedral", Float)
        if key not in self._device:
            self._device[key] = _octahedral_texture(self.octahedral, Texture2f, TensorXf)
        tex = self._device[key]
        # Inside a symbolic loop with gradients (prb), the prepared gradient table differentiates.
        grad = dr.grad_enabled(d) and self.octahedral_grad is not None
        u = self.solid._to_canonical_drjit(dr.detach(d) if grad else d)
        px, py = unit_to_octahedral(u)
        pos = Array2f(dr.fma(px, 0.5, 0.5), dr.fma(py, 0.5, 0.5))
        value = tex.eval(pos)[0]
        if grad:
            value = _gradient_value(dr, value, d, [t.eval(pos)[0] for t in self._gradient_textures(Texture2f, TensorXf)])
        dom = self.domain
        if dom.theta0 <= 0.0 and dom.theta1 >= math.pi:
            return value
        lo, hi = self.cos_range
        return dr.select(_in_cos_range(dr, u, lo, hi), value, 0.0)

    def canonical_lookup(self, u, inv_norm):
        """Candela toward the canonical-frame direction ``u`` (any length but zero; 1/|u| given
        as ``inv_norm``), without a derivative, in the fewest traced operations: Dr.Jit records a
        point's code once per luminaire and render, so a scene of N separate points pays for
        each operation here N times a render. The meridian's lookup for a rotationally symmetric
        solid, else the arithmetic of ``_evaluate_octahedral_drjit`` on whole 2-vectors. Only for a
        solid with an octahedral table (``self.octahedral``)."""
        import drjit as dr
        if self.meridian is not None:
            return self._meridian_drjit(u, inv_norm)
        entry = self._device.get(type(u))
        if entry is None:
            Float, UInt32, Array2f, Texture2f, TensorXf = _backend_types(u)
            key = ("octahedral", Float)
            if key not in self._device:
                self._device[key] = _octahedral_texture(self.octahedral, Texture2f, TensorXf)
            entry = self._device[type(u)] = (Array2f, self._device[key])
        Array2f, texture = entry
        p = Array2f(u.x, u.y) * dr.rcp(dr.abs(u.x) + dr.abs(u.y) + dr.abs(u.z))
        lo, hi = self.cos_range
        if lo < -1e-6:          # light above the horizon: the lower half of the map is folded
            q = dr.abs(p)
            p = dr.select(u.z < 0, dr.copysign(1.0 - Array2f(q.y, q.x), p), p)
        value = texture.eval(dr.fma(p, 0.5, 0.5))[0]
        if lo <= -1.0 and hi >= 1.0:
            return value
        return dr.select(_cos_inside(dr, u.z * inv_norm, lo, hi), value, 0.0)    # dark outside [lo, hi]

    def _gradient_textures(self, Texture2f, TensorXf):
        key = ("gradient", Texture2f)
        if key not in self._device:
            self._device[key] = _gradient_textures(self.octahedral_grad, Texture2f, TensorXf)
        return self._device[key]

    def evaluate_drjit(self, d, active=True):
        """The table's value. Differentiated with respect to d where Dr.Jit can differentiate a
        kernel loop (outside symbolic loops: photometric_direct, design), the derivative is the
        kernel solid's; inside one (prb's, whose reverse pass cannot replay a nested loop), the
        prepared gradient table's, else the table's own cell slopes."""
        import drjit as dr
        if dr.grad_enabled(d) and not dr.flag(dr.JitFlag.SymbolicScope):
            exact = self.solid.evaluate_drjit(d)
            return self._evaluate_table_drjit(dr.detach(d), active) + (exact - dr.detach(exact))
        return self._evaluate_table_drjit(d, active)

    def _evaluate_table_drjit(self, d, active=True):
        import drjit as dr
        if self.meridian is not None and not (dr.grad_enabled(d) and self.octahedral_grad is not None):
            u = self.solid._to_canonical_drjit(d)
            return self._meridian_drjit(u, _inv_norm(dr, u))
        if self.octahedral is not None:
            return self._evaluate_octahedral_drjit(d, active)
        Float, UInt32, Array2f, Texture2f, TensorXf = _backend_types(d)
        if Float not in self._device:
            data = TensorXf(self.table.astype(np.float32).reshape(self.n_theta, self.n_phi, 1))
            self._device[Float] = Texture2f(data, filter_mode=dr.FilterMode.Linear, wrap_mode=dr.WrapMode.Clamp)
        tex = self._device[Float]
        # Angles do not need a unit vector: d may have any length.
        u = self.solid._to_canonical_drjit(d)
        theta = dr.atan2(dr.sqrt(dr.fma(u[0], u[0], u[1] * u[1])), u[2])
        phi = dr.atan2(u[1], u[0])
        # Texel centres sit at (i + 0.5)/N: node i of the table is texel i.
        x = dr.fma(phi, (self.n_phi - 1) / (2 * math.pi * self.n_phi), (0.5 * (self.n_phi - 1) + 0.5) / self.n_phi)
        y = dr.fma(theta, (self.n_theta - 1) / (math.pi * self.n_theta), 0.5 / self.n_theta)
        dom = self.domain
        if dom.full_azimuth and dom.theta0 <= 0.0 and dom.theta1 >= math.pi:
            return _table_value(dr, tex, Array2f(x, y))    # the whole sphere is measured: no range test
        covered = (theta >= dom.theta0 - 1e-6) & (theta <= dom.theta1 + 1e-6)
        if not dom.full_azimuth:
            covered &= (phi >= dom.phi0 - 1e-6) & (phi <= dom.phi1 + 1e-6)
        return dr.select(covered, _table_value(dr, tex, Array2f(x, y), covered), 0.0)
