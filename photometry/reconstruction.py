"""Reconstruction of the photometric solid: hierarchical singular integrals.

The solid is a sum of levels; level ℓ is a sum of compactly supported kernels

    K(p, t) = 3 (t − p)² / (2π (1 − p)³)  for t = X·Y > p, else 0,

(∫ K dω = 1, support a cap of angular radius α = arccos p), centred on a
spherical Fibonacci lattice of spacing α/2, each level with half the support
of the one above and fitted to the residual of the levels above (Noé et al.).
Two ways to find the kernel weights are offered:

* ``method="published"``: the published discretised singular integral. Kernel
  centres are pre-interpolated directions (bilinear on the measured grid), each
  kernel weighted by the residual there times one constant Δω per level,
  chosen by least squares over the measured points (``delta_omega="lsq"``)
  or to preserve the level's flux (``delta_omega="flux"``). 5 levels from 90°.
* ``method="lsq"`` (default): per-kernel weights by damped least squares over
  the measured points (weighted ×10) and the pre-interpolated directions, with
  the zonal flux as a constraint row. A watch set (a 1° lattice, and points inside
  every cell of the measured grid, which are dense where the bilinear model has its
  pole cones) compares the sum with the bilinear model everywhere; where it strays,
  or dips below zero, those directions join the next level's rows. Levels are added
  until the measured directions are within ``tolerance`` × peak and the watch set
  within ``model_tolerance`` (up to 9 levels, finest 0.35°); kernels whose support
  sees no residual are pruned. Rows weigh relative errors (floor κ·peak, κ = 0.05).
  The model it follows is the bilinear one flux-reconciled: on coarse grids the
  bilinear model carries a different flux from the zonal sum the solid must keep (up
  to 3.6 % on 22.5° steps), and that difference is removed between the measured γ
  rings (``Fitter.reconcile_flux``) rather than taken by the constraint from the
  brightest directions; a fit that still misses a target is redone with κ = 0.25,
  then 1. The published form reaches 1 % of peak at the measured directions on 2 of
  9 real files.

The symmetry used is the one the data has (``Photometry.detected_symmetry``), not
only the one the file declares: identical planes written as 0/360 are rotational.
Symmetric files are fitted on their fundamental domain with mirrored kernel
images, and evaluated at the query folded into that domain, so the solid is
symmetric to float precision. Outside the measured range the solid is zero.
Evaluation touches only the kernels listed for the query's cell of a
(θ, φ) grid per level, so its cost does not grow with the kernel count.
"""

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import sphere
from .errors import PhotometryWarning

# Mirror planes of each symmetry in the canonical frame: (axis, sign) folds
# u[axis] to sign·|u[axis]|. Rotational symmetry folds onto the meridian φ = 0.
SYMMETRIES = {
    "none": ((), False),
    "bilateral_0_180": (((1, 1.0),), False),     # I(C) = I(360° − C): u_y ≥ 0
    "bilateral_90_270": (((0, -1.0),), False),   # I(C) = I(180° − C): u_x ≤ 0
    "quadrant": (((0, 1.0), (1, 1.0)), False),
    "rotational": (((0, 1.0),), True),
    "lateral": (((2, 1.0),), False),             # Type A/B: I(H) = I(−H)
    "vertical": (((1, 1.0),), False),            # Type A/B: I(V) = I(−V)
    "lateral_vertical": (((2, 1.0), (1, 1.0)), False),
}


@dataclass
class Level:
    """One level: kernels of support α (1 − p = omp) with weights ``weight``
    (the peak candela each kernel adds), centres in the canonical frame."""

    alpha: float
    omp: float
    centres: np.ndarray          # (m, 3) float64, inside the fundamental domain
    weight: np.ndarray           # (m,) float64
    flux_coef: np.ndarray        # (m,) lumens per unit weight
    stats: dict = field(default_factory=dict)


def _lit_rings(candela):
    """First and last γ (V) ring of the range the solid covers: the measured range less the
    rings at its ends on which every plane is zero, keeping the zero ring next to the light
    (the bilinear model falls to zero there). The trimmed range carries the same zonal flux
    and the same bilinear model, but kernels no longer have to hold a zero over it: a narrow
    beam's kernels ring by a fraction of a percent of the peak, which over a zero hemisphere
    clamped at zero is a percent of the flux."""
    n = candela.shape[1]
    lit = np.nonzero(np.any(candela != 0.0, axis=0))[0]
    if len(lit) == 0 or n < 2:
        return 0, n - 1
    return max(int(lit[0]) - 1, 0), min(int(lit[-1]) + 1, n - 1)


class Domain:
    """Coverage (the measured θ/φ range, less its unlit end rings: ``_lit_rings``, unless
    ``trim`` is off, as for the published method, whose kernels have no margin past a boundary)
    and symmetry folding of one photometry."""

    def __init__(self, model, symmetry=None, trim=True):
        self.symmetry = model.symmetry if symmetry is None else symmetry
        self.mirrors, self.rotational = SYMMETRIES.get(self.symmetry, ((), False))
        th, ph = np.radians(model.theta_deg), np.radians(model.phi_deg)
        j0, j1 = _lit_rings(model.candela) if trim and hasattr(model, "candela") else (0, len(th) - 1)
        self.theta0, self.theta1 = float(th[j0]), float(th[j1])
        self.full_azimuth = bool(model.full_azimuth)
        self.phi0, self.phi1 = float(ph[0]), float(ph[-1])
        self.order = 2 ** len(self.mirrors) if not self.rotational else 1

    def fold(self, u):
        u = np.array(u, dtype=np.float64, copy=True)
        if self.rotational:
            return np.stack([np.hypot(u[..., 0], u[..., 1]), np.zeros(u.shape[:-1]), u[..., 2]], -1)
        for axis, sign in self.mirrors:
            u[..., axis] = sign * np.abs(u[..., axis])
        return u

    def in_domain(self, u, margin=0.0):
        ok = np.ones(u.shape[:-1], dtype=bool)
        for axis, sign in self.mirrors:
            ok &= sign * u[..., axis] >= -margin
        if self.rotational:
            ok &= np.abs(u[..., 1]) <= margin
        return ok

    def covered(self, u, margin=0.0):
        theta, phi = sphere.angles(u)
        ok = (theta >= self.theta0 - 1e-9 - margin) & (theta <= self.theta1 + 1e-9 + margin)
        if not self.full_azimuth:
            ok &= (phi >= self.phi0 - 1e-9 - margin) & (phi <= self.phi1 + 1e-9 + margin)
        return ok

    def images(self, centres):
        """Kernel entries: every mirror image of every centre, with its owner index."""
        owner = np.arange(len(centres))
        entries, owners = [centres], [owner]
        flips = [axis for axis, _ in self.mirrors]
        for mask in range(1, 2 ** len(flips)):
            c = centres.copy()
            for b, axis in enumerate(flips):
                if mask >> b & 1:
                    c[:, axis] = -c[:, axis]
            entries.append(c)
            owners.append(owner)
        return np.concatenate(entries), np.concatenate(owners)


def _flux_coefficients(domain, centres, alpha, omp, n_rings=1024, n_phi_rings=64, n_beta=128):
    """Lumens per unit kernel weight: the integral, over the covered sphere, of the
    kernel and its mirror images = |G| × ∫ over the covered part of its cap.

    The cap is integrated ring by ring (midpoint rule in t = cos ρ: the covered
    fraction of a ring has square-root kinks where rings touch the boundary, so
    many rings beat few Gauss nodes); on each ring the part with θ0 ≤ θ ≤ θ1 is an
    arc found in closed form from cos θ = cos θc cos ρ + sin θc sin ρ cos β
    (β from the direction to the pole). φ limits (Types A/B) are resolved by
    sampling β on the ring.
    """
    if domain.rotational:
        return _flux_coefficients_rotational(domain, centres, alpha, omp)
    scale = 2.0 * np.pi * omp / 3.0               # ∫ s² dω over a full cap, s = (t−p)/(1−p)
    theta, phi = sphere.angles(centres)
    def rings(n):
        s = (np.arange(n) + 0.5) / n
        w = (s + 0.5 / n) ** 3 - (s - 0.5 / n) ** 3      # exact kernel mass 3∫s² ds of each ring
        cos_rho = 1.0 - (1.0 - s) * omp
        return w, cos_rho, np.sqrt((1.0 - s) * omp * (1.0 + cos_rho))
    ring_w, cos_rho, sin_rho = rings(n_rings)
    cov = np.ones(len(centres))
    lo_cut = domain.theta0 > 1e-9
    hi_cut = domain.theta1 < np.pi - 1e-9
    near = np.zeros(len(centres), dtype=bool)
    if lo_cut:
        near |= theta - alpha < domain.theta0
    if hi_cut:
        near |= theta + alpha > domain.theta1
    phi_near = np.zeros(len(centres), dtype=bool)
    if not domain.full_azimuth:
        half = np.where((theta > alpha) & (theta < np.pi - alpha),
                        np.arcsin(np.clip(np.sin(alpha) / np.maximum(np.sin(theta), 1e-300), 0, 1)), np.pi)
        phi_near = (phi - half < domain.phi0) | (phi + half > domain.phi1)
    idx = np.nonzero(near & ~phi_near)[0]
    if len(idx):
        ct, st = np.cos(theta[idx])[:, None], np.sin(theta[idx])[:, None]
        denom = np.maximum(st * sin_rho[None, :], 1e-300)
        base = ct * cos_rho[None, :]
        q1 = (math.cos(domain.theta1) - base) / denom if hi_cut else np.full_like(base, -2.0)
        q0 = (math.cos(domain.theta0) - base) / denom if lo_cut else np.full_like(base, 2.0)
        frac = np.maximum(np.arccos(np.clip(q1, -1, 1)) - np.arccos(np.clip(q0, -1, 1)), 0.0) / np.pi
        cov[idx] = frac @ ring_w
    idx = np.nonzero(phi_near)[0]
    if len(idx):
        ring_w, cos_rho, sin_rho = rings(n_phi_rings)
        n_rings = n_phi_rings
        beta = (np.arange(n_beta) + 0.5) * 2.0 * np.pi / n_beta
        t1, t2 = sphere.tangent_frames(centres[idx])
        for i0 in range(0, len(idx), 256):
            sl = slice(i0, i0 + 256)
            c, a1, a2 = centres[idx][sl], t1[sl], t2[sl]
            ring = np.cos(beta)[None, None, :, None] * a1[:, None, None, :] + \
                np.sin(beta)[None, None, :, None] * a2[:, None, None, :]
            pts = cos_rho[None, :, None, None] * c[:, None, None, :] + sin_rho[None, :, None, None] * ring
            inside = domain.covered(pts.reshape(-1, 3)).reshape(len(c), n_rings, n_beta).mean(axis=2)
            cov[idx[sl]] = inside @ ring_w
    return domain.order * scale * cov


def _flux_coefficients_rotational(domain, centres, alpha, omp):
    """Rotational: 2π ∫ [k(X·Y) + k(X·Y')] sin θ dθ over the covered θ range, X on the
    meridian, Y' the mirror image of Y across the axis (angle −θ_i, or 2π − θ_i)."""
    x, w = np.polynomial.legendre.leggauss(24)
    theta_i = np.arctan2(centres[:, 0], centres[:, 2])
    out = np.zeros(len(centres))
    for centre, sign in ((theta_i, -1.0), (-theta_i, 1.0), (2 * np.pi - theta_i, 1.0)):
        lo = np.clip(centre - alpha, domain.theta0, domain.theta1)
        hi = np.clip(centre + alpha, domain.theta0, domain.theta1)
        half = 0.5 * (hi - lo)
        th = 0.5 * (hi + lo)[:, None] + half[:, None] * x[None, :]
        # chord² = 4 sin²((θ − θ_i)/2) to the centre, 4 sin²((θ + θ_i)/2) to its image
        s = 1.0 - (2.0 * np.sin(0.5 * (th + sign * theta_i[:, None])) ** 2) / omp
        out += 2.0 * np.pi * half * ((np.maximum(s, 0.0) ** 2 * np.sin(th)) @ w)
    return out


class _NormalEquations:
    """Damped normal equations (AᵀA + λ²I) x = y of a sparse A (rows, cols, vals; repeated
    entries add up), solved by Jacobi-preconditioned conjugate gradients. AᵀA is formed once
    (scipy.sparse): a product with it costs a seventh of Aᵀ(A x) in numpy (measured on the
    largest level of a 73 × 361 road lantern file: 0.8 ms against 6.4 ms, 150 a solve)."""

    def __init__(self, rows, cols, vals, m, n, damp):
        from scipy import sparse
        self.a = sparse.csr_matrix((vals, (rows, cols)), shape=(m, n))
        self.normal = (self.a.T @ self.a).tocsr()
        self.n = n
        self.damp2 = damp * damp
        self.diag = self.normal.diagonal() + self.damp2

    def apply(self, x):
        return self.normal @ x + self.damp2 * x

    def rmatvec(self, b):
        return self.a.T @ b

    def solve(self, y, iters=150, tol=1e-6):
        x = np.zeros(self.n)
        r = y.copy()
        z = r / self.diag
        p = z.copy()
        rz = float(r @ z)
        stop = tol * tol * float(y @ y)
        for _ in range(iters):
            if float(r @ r) <= stop or rz == 0.0:
                break
            q = self.apply(p)
            a = rz / float(p @ q)
            x += a * p
            r -= a * q
            z = r / self.diag
            rz_new = float(r @ z)
            p = z + (rz_new / rz) * p
            rz = rz_new
        return x


def _constrained_lsq(rows, cols, vals, b, n, damp, coef=None, target=0.0):
    """min |A x − b|² + λ²|x|², subject to coef·x = target when coef is given."""
    ne = _NormalEquations(rows, cols, vals, len(b), n, damp)
    x0 = ne.solve(ne.rmatvec(b))
    if coef is None:
        return x0
    z = ne.solve(coef)
    cz = float(coef @ z)
    return x0 if cz <= 0 else x0 + (target - float(coef @ x0)) / cz * z


class Fitter:
    """Builds the levels of a solid from a ``Photometry``."""

    def __init__(self, model, domain):
        self.model, self.domain = model, domain
        self.peak = max(model.max_candela, 0.0)
        self.flux_target = model.flux()
        T, P = np.meshgrid(np.radians(model.theta_deg), np.radians(model.phi_deg))
        u = domain.fold(sphere.unit(T, P).reshape(-1, 3))
        values = model.candela.reshape(-1)
        # Nodes that fold onto one direction (mirror images, a pole, equal planes of a detected
        # symmetry) become one node with their mean value.
        key = np.round(u * 1e9).astype(np.int64)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.reshape(-1)
        mean = np.bincount(inverse, values) / np.bincount(inverse)
        order = np.argsort(first)
        self.nodes, self.node_values = u[first[order]], mean[order]

    def bilinear_flux(self):
        """Flux of the followed model (``sample``) over its range."""
        u, w = self.quadrature()
        return float(self.sample(u) @ w)

    def quadrature(self):
        """Canonical nodes and solid angles that integrate the followed model (``sample``)
        over the measured range: the bilinear model exactly, its flux reconciliation closely."""
        m = self.model
        u, w = m.quadrature(theta_step_deg=1.0, phi_step_deg=2.0, order=2, rotational=len(m.phi_deg) == 1)
        return u @ m.frame, w

    def bilinear(self, u):
        """Bilinear pre-interpolation of the measured grid at canonical unit vectors."""
        theta, phi = sphere.angles(u)
        phi_deg = np.degrees(phi)
        if self.model.full_azimuth:
            phi_deg = np.mod(phi_deg, 360.0)
        return self.model.sample_canonical(np.degrees(theta), phi_deg)

    def sample(self, u):
        """The model the kernels follow: the bilinear pre-interpolation, flux-reconciled
        (``reconcile_flux``) when that has been asked for."""
        f = self.bilinear(u)
        if self.flux_correction:
            f = f - self.flux_correction * self._bubble(u) * self._share(f)
        return f

    flux_correction = 0.0
    SHARE_FLOOR = 0.1

    def _bubble(self, u):
        """4s(1 − s) of the position s ∈ [0, 1] of θ between the measured γ (or V) rings around
        it: zero on every measured ring (so at every measured direction), one halfway."""
        theta = np.degrees(sphere.angles(u)[0])
        t = self.model.theta_deg
        if len(t) < 2:
            return np.zeros(len(theta))
        i = np.clip(np.searchsorted(t, theta, side="right") - 1, 0, len(t) - 2)
        s = np.clip((theta - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
        return 4.0 * s * (1.0 - s)

    def _share(self, f):
        """How much of the correction a direction of bilinear value f takes: about f in dark
        zones (a zero stays zero, nothing goes negative), about the peak where it is bright (the
        difference is spread evenly in candela, which keeps the largest deviation least)."""
        return f * self.peak / (np.maximum(f, 0.0) + self.SHARE_FLOOR * self.peak)

    def reconcile_flux(self):
        """Make the followed model carry the zonal flux. On coarse grids the bilinear model's
        flux differs from the zonal sum the solid must keep (quadrature error, up to 3.6 %
        on 22.5° steps); fitting the kernels to the bilinear model under a flux constraint
        takes the whole difference from the brightest directions. Instead the difference is
        removed (or added) between the measured rings, in proportion to ``_bubble`` ×
        ``_share``, so the measured directions stay exact and the deviation from the
        bilinear model is spread as thin as it can be. Returns the largest deviation it
        makes, as a fraction of the peak."""
        self.flux_correction = 0.0
        if self.peak <= 0 or self.flux_target <= 0:
            return 0.0
        u, w = self.quadrature()
        f = self.bilinear(u)
        shape = self._bubble(u) * self._share(f)
        removable = float(shape @ w)
        gap = float(f @ w) - self.flux_target
        if removable <= 0 or abs(gap) <= 1e-6 * self.flux_target:
            return 0.0
        self.flux_correction = gap / removable
        return abs(self.flux_correction) * float(shape.max()) / self.peak

    def watch_lattice(self, spacing):
        """Lattice directions in the domain with the full-sphere solid angle each stands for
        (a rotational domain is one meridian: there it is ten times finer, as cheap)."""
        d = self.domain
        if d.rotational:
            spacing = spacing / 10.0
        u = self.lattice(spacing)
        if d.rotational:
            theta = np.arctan2(u[:, 0], u[:, 2])
            return u, 2.0 * np.pi * np.sin(theta) * spacing
        return u, np.full(len(u), 4.0 * np.pi / sphere.count_for_spacing(spacing) * d.order)

    def cell_points(self, per_cell=4, min_step_deg=1.0):
        """Directions inside the cells of the measured (θ, φ) grid, ``per_cell`` a side at
        quarter positions, folded into the domain: the bilinear model is bilinear in (θ, φ),
        so its shape between nodes (and its cone at a pole) shows there, at a density in
        solid angle that grows towards the poles, where a lattice is thinnest. Cells already
        finer than ``min_step_deg`` (the 1° lattice sees them) are skipped."""
        m, d = self.model, self.domain
        th, ph = m.theta_deg, m.phi_deg
        f = (np.arange(per_cell) + 0.5) / per_cell
        if d.rotational or len(ph) == 1:
            lo, step = th[:-1], np.diff(th)
            t = (lo[:, None] + step[:, None] * np.concatenate([f, [1 / 16, 1 / 64]])[None, :]).ravel()
            t = t[np.repeat(step > min_step_deg / 4, per_cell + 2)]
            return d.fold(sphere.unit(np.radians(t), np.zeros_like(t))) if len(t) else np.zeros((0, 3))
        t0, t1 = th[:-1], th[1:]
        p0, p1 = ph[:-1], ph[1:]
        T0, P0 = np.meshgrid(t0, p0, indexing="ij")
        T1, P1 = np.meshgrid(t1, p1, indexing="ij")
        wide = ((T1 - T0) > min_step_deg) | ((P1 - P0) * np.sin(np.radians(0.5 * (T0 + T1))) > min_step_deg)
        T0, T1, P0, P1 = T0[wide], T1[wide], P0[wide], P1[wide]
        a, b = np.meshgrid(f, f, indexing="ij")
        t = (T0[:, None] + (T1 - T0)[:, None] * a.ravel()[None, :]).ravel()
        p = (P0[:, None] + (P1 - P0)[:, None] * b.ravel()[None, :]).ravel()
        # A cell on a pole holds the model's cone there: two more rings close to the pole.
        for pole, near in ((T0 <= 1e-9, T0 + (T1 - T0) * np.array([[1 / 16], [1 / 64]])),
                           (T1 >= 180.0 - 1e-9, T1 - (T1 - T0) * np.array([[1 / 16], [1 / 64]]))):
            if np.any(pole):
                tt = np.repeat(near[:, pole][..., None], per_cell, axis=-1)
                pp = P0[pole][None, :, None] + (P1 - P0)[pole][None, :, None] * f[None, None, :]
                t = np.concatenate([t, tt.ravel()])
                p = np.concatenate([p, np.broadcast_to(pp, tt.shape).ravel()])
        u = sphere.unit(np.radians(t), np.radians(p))
        u = d.fold(u)
        key = np.round(u * 1e7).astype(np.int64)
        _, first = np.unique(key, axis=0, return_index=True)
        return u[np.sort(first)]

    def lattice(self, spacing, margin=0.0):
        """Quasi-uniform directions of the given spacing inside the domain and coverage."""
        d = self.domain
        if d.rotational:
            th = np.arange(d.theta0 - margin, d.theta1 + margin + 1e-12, spacing)
            th = np.clip(th, 0.0, np.pi)
            return np.unique(sphere.unit(th, np.zeros_like(th)), axis=0)
        u = sphere.fibonacci(sphere.count_for_spacing(spacing))
        return u[d.in_domain(u, margin=margin) & d.covered(u, margin=margin)]


def _near(points, centres, alpha):
    """Mask of points within about α (a cell of chord α, dilated once) of any centre."""
    h = math.sqrt(2.0 * sphere.one_minus_cos(alpha))
    n = int(math.ceil(2.0 / h)) + 3

    def key(c):
        return (c[:, 0] * n + c[:, 1]) * n + c[:, 2]
    cc = np.floor((centres + 1.0) / h).astype(np.int64) + 1
    shifts = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])
    keys = np.unique(key((cc[:, None, :] + shifts[None]).reshape(-1, 3)))
    cp = np.floor((points + 1.0) / h).astype(np.int64) + 1
    return np.isin(key(cp), keys)


def _thin(points, spacing):
    """Indices of a subset with at most one point per cell of size `spacing` (radians)."""
    h = max(spacing, 1e-9)
    cells = np.floor((points + 1.0) / h).astype(np.int64)
    n = int(np.ceil(2.0 / h)) + 2              # one integer per cell: a 1-D unique is far cheaper
    _, first = np.unique((cells[:, 0] * n + cells[:, 1]) * n + cells[:, 2], return_index=True)
    return np.sort(first)


PRE_DENSITY = 2.0 * math.sqrt(2.0)


def fit_lsq(fitter, levels=None, tolerance=0.008, relative_floor=None, model_tolerance=0.015, reconcile=True,
            **options):
    """The least-squares hierarchy (see ``_fit_lsq_once``). Without a given ``relative_floor``
    κ, rows weigh relative errors (κ = 0.05, which keeps dark zones dark); when that fit misses
    a target (measured directions within ``tolerance``, the bilinear model within
    ``model_tolerance``, flux after clamping within 0.4 %), as on coarse grids whose bilinear
    model carries more flux than the zonal sum the fit must keep (refits are tried only where
    the two differ by more than 0.25 %), it is refitted with the difference spread wider
    (κ = 0.25, then 1) and the best fit is kept."""
    reconciled = fitter.reconcile_flux() if reconcile else 0.0
    if relative_floor is not None:
        out = _fit_lsq_once(fitter, levels, tolerance, relative_floor=relative_floor,
                            model_tolerance=model_tolerance, **options)
        _note_reconciliation(out, fitter, reconciled)
        return out
    best = None
    gap = abs(fitter.bilinear_flux() / fitter.flux_target - 1.0) if fitter.flux_target > 0 else 0.0
    # Wider weights help only where the bilinear model and the zonal sum disagree on the flux.
    for kappa in (0.05, 0.25, 1.0) if gap > 0.0025 else (0.05,):
        out = _fit_lsq_once(fitter, levels, tolerance, relative_floor=kappa, model_tolerance=model_tolerance,
                            **options)
        if out:
            out[-1].stats["relative_floor"] = kappa
        score = _miss(out, fitter, tolerance, model_tolerance)
        if best is None or score < best[0]:
            best = (score, out)
        if score <= 1.0:
            break
    out = best[1]
    _note_reconciliation(out, fitter, reconciled)
    dips = out[-1].stats.get("flux_excess", 0.0) if out else 0.0
    if dips > 0.005:
        warnings.warn(f"{fitter.model.path}: the reconstructed solid carries {100 * dips:.2f} % more flux than the "
                      "zonal sum (negative dips of the kernel sum clamped at zero could not be compensated "
                      "without moving the measured directions)", PhotometryWarning)
    return out


def _note_reconciliation(levels, fitter, deviation):
    if levels:
        levels[-1].stats["flux_reconciliation"] = {"correction": fitter.flux_correction,
                                                   "max_deviation": deviation}


def _miss(levels, fitter, tolerance, model_tolerance, flux_tolerance=0.004):
    """How far a fit is from its targets: the largest of error/target (≤ 1: all met)."""
    if not levels or fitter.flux_target <= 0 or tolerance <= 0:
        return 0.0           # no target (tolerance 0: a fixed number of levels)
    st = levels[-1].stats
    return max(st["max_error"] / tolerance, st["model_error"] / model_tolerance,
               st.get("flux_excess", 0.0) / flux_tolerance)


def _fit_lsq_once(fitter, levels=None, tolerance=0.008, alpha0_deg=90.0, node_weight=10.0,
                  prune=0.5, damp=1e-3, negative_flux=0.001, relative_floor=0.05, prune_weight=1e-3,
                  prune_flux=1e-5, model_tolerance=0.015, progress=None):
    """Per-kernel least squares, level by level (see the module docstring).

    Besides the measured directions, a 1° watch lattice compares the kernel sum with the
    bilinear pre-interpolation everywhere: directions where it strays by more than half of
    ``model_tolerance`` × peak, or dips below zero, join the fit of the next level (their
    target is the bilinear value), and levels are added until the measured directions are
    within ``tolerance``, the lattice within ``model_tolerance`` and the flux that clamping
    at zero would add is below ``negative_flux`` of the total.
    """
    d, peak = fitter.domain, fitter.peak
    max_levels = 9 if levels is None else int(levels)
    out = []
    nodes, r_nodes = fitter.nodes, fitter.node_values.astype(np.float64).copy()
    watch, watch_sr = fitter.watch_lattice(math.radians(1.0))
    cells = fitter.cell_points()
    watch = np.concatenate([watch, cells])
    watch_sr = np.concatenate([watch_sr, np.zeros(len(cells))])    # the lattice alone estimates flux
    f_watch = fitter.sample(watch)
    r_watch = f_watch.copy()
    flux = 0.0
    if peak <= 0:
        return out
    for ell in range(max_levels):
        alpha = math.radians(alpha0_deg) / 2 ** ell
        omp = sphere.one_minus_cos(alpha)
        centres = fitter.lattice(alpha / 2.0, margin=alpha / 4.0)
        below = r_watch > f_watch + 0.1 * tolerance * peak
        negative = np.nonzero(below | (np.abs(r_watch) > prune * model_tolerance * peak))[0] if ell else \
            np.zeros(0, dtype=np.int64)
        dipping = below[negative]
        extra, r_extra = watch[negative], r_watch[negative]
        known = np.concatenate([nodes, extra])
        r_known = np.concatenate([r_nodes, r_extra])
        pn, cn, kn = sphere.level_matrix(d, known, centres, omp)
        # Prune: a kernel is fitted only where a measured direction in its support
        # is still off by more than prune·tolerance·peak, or the sum dips below
        # zero (the first level is complete).
        f_known = np.concatenate([fitter.node_values, f_watch[negative]])
        scale = np.maximum(np.abs(f_known), relative_floor * peak)
        off = np.abs(r_known) > prune * tolerance * scale
        off[len(nodes):] = True
        active = np.ones(len(centres), dtype=bool) if ell == 0 else \
            np.bincount(cn, off[pn], minlength=len(centres)) > 0
        if not np.any(active):
            break
        remap = np.cumsum(active) - 1
        keep = active[cn]
        pn, cn, kn = pn[keep], remap[cn[keep]], kn[keep]
        centres = centres[active]
        n = len(centres)
        # Pre-interpolated directions fill the holes between measured ones, near the active kernels.
        pre = fitter.lattice(alpha / PRE_DENSITY)
        if ell > 0 and not d.rotational:
            pre = pre[_near(pre, centres, alpha)]
        f_pre = fitter.sample(pre)
        r_pre = f_pre - sphere.evaluate_levels(d, out, pre)
        pp, cp, kp = sphere.level_matrix(d, pre, centres, omp)
        # Measured directions far denser than the level's kernels add cost, not
        # information: its rows use at most one per cell of a quarter of the spacing.
        rows_ok = np.zeros(len(known), dtype=bool)
        rows_ok[_thin(known, alpha / 8.0)] = True
        keep = rows_ok[pn]
        pn_fit, cn_fit, kn_fit = pn[keep], cn[keep], kn[keep]
        known_rows = np.unique(pn_fit)
        pre_rows = np.unique(pp)
        row_n = np.full(len(known), -1)
        row_n[known_rows] = np.arange(len(known_rows))
        row_p = np.full(len(pre), -1)
        row_p[pre_rows] = len(known_rows) + np.arange(len(pre_rows))
        # Rows weigh relative errors where the intensity is low (κ·peak floor), so the
        # flux constraint moves light where there is light, not into dark zones.
        w_known = math.sqrt(node_weight) * peak / (np.abs(f_known) + relative_floor * peak)
        # Where the sum dips below zero the weight stays that of dark-zone accuracy whatever κ:
        # clamping would hand the flux taken there straight back.
        dips = np.concatenate([np.zeros(len(nodes), dtype=bool), dipping])
        w_known[dips] = math.sqrt(node_weight) * peak / (np.abs(f_known[dips]) + 0.05 * peak)
        w_pre = peak / (np.abs(f_pre) + relative_floor * peak)
        rows = np.concatenate([row_n[pn_fit], row_p[pp]])
        cols = np.concatenate([cn_fit, cp])
        vals = np.concatenate([kn_fit * w_known[pn_fit], kp * w_pre[pp]])
        rhs = np.concatenate([r_known[known_rows] * w_known[known_rows], r_pre[pre_rows] * w_pre[pre_rows]])
        coef = _flux_coefficients(d, centres, alpha, omp)
        target = fitter.flux_target - flux
        x = _constrained_lsq(rows, cols, vals, rhs, n, damp, coef=coef, target=target)
        # Kernels that carry almost nothing are dropped and the rest refitted (memory); one weak at
        # the peak still counts where it holds a dark zone's flux (its ringing clamped is flux).
        small = (np.abs(x) < prune_weight * peak) & (np.abs(x) * coef < prune_flux * fitter.flux_target)
        if ell > 0 and np.any(small) and not np.all(small):
            big = ~small
            remap = np.cumsum(big) - 1
            sel = big[cols]
            x_big = _constrained_lsq(rows[sel], remap[cols[sel]], vals[sel], rhs, int(big.sum()), damp,
                                     coef=coef[big], target=target)
            centres, coef, n = centres[big], coef[big], int(big.sum())
            sel = big[cn]
            pn, cn, kn = pn[sel], remap[cn[sel]], kn[sel]
            x = x_big
        lv = Level(alpha, omp, centres, x, coef)
        measured = pn < len(nodes)
        r_new = r_nodes - np.bincount(pn[measured], x[cn[measured]] * kn[measured], minlength=len(nodes))
        err = float(np.max(np.abs(r_new))) / peak
        r_watch_new = r_watch - sphere.evaluate_levels(d, [lv], watch)
        model_err = float(np.max(np.abs(r_watch_new), initial=0.0)) / peak
        if out and err > tolerance >= out[-1].stats["max_error"] and \
                model_err >= out[-1].stats["model_error"]:
            break            # a level that undoes the accuracy reached, and follows the model no better
        out.append(lv)
        flux += float(coef @ x)
        r_nodes = r_new
        r_watch = r_watch_new
        clamp = float(np.maximum(r_watch - f_watch, 0.0) @ watch_sr)
        clamp /= max(fitter.flux_target, 1e-300)
        flux_err = flux / fitter.flux_target - 1.0 if fitter.flux_target > 0 else 0.0
        lv.stats = {"level": ell, "alpha_deg": math.degrees(alpha), "kernels": n,
                    "max_error": err, "model_error": model_err, "flux_error": flux_err, "clamp_flux": clamp}
        if progress:
            progress(lv.stats)
        if err <= tolerance and clamp <= negative_flux and model_err <= model_tolerance:
            break
    _compensate_clamping(fitter, out, r_nodes, f_watch - r_watch, watch_sr, tolerance)
    return out


def _compensate_clamping(fitter, levels, r_nodes, values, watch_sr, tolerance):
    """Evaluation clamps the kernel sum at zero, which adds the flux of its negative
    dips. Where dips remain, scale every weight by Φ/(Φ + dips) so the clamped solid
    carries the zonal flux, if the measured directions stay within 1.2 × tolerance."""
    if not levels or fitter.flux_target <= 0:
        return
    peak = fitter.peak
    dips = float(np.maximum(-values, 0.0) @ watch_sr)
    kappa = fitter.flux_target / (fitter.flux_target + dips)
    fitted = fitter.node_values - r_nodes
    err = float(np.max(np.abs(kappa * fitted - fitter.node_values))) / peak
    excess = dips / fitter.flux_target
    if dips > 0 and err <= 1.2 * tolerance:
        for lv in levels:
            lv.weight = lv.weight * kappa
        levels[-1].stats["clamp_compensation"] = kappa
        levels[-1].stats["max_error"] = err
        dips *= kappa
        excess = 0.0
    levels[-1].stats["clamp_flux_lm"] = dips
    levels[-1].stats["flux_excess"] = excess       # of the clamped solid over the zonal flux


def fit_published(fitter, levels=5, delta_omega="lsq", alpha0_deg=90.0, tolerance=0.0, progress=None):
    """The published hierarchy: kernels at pre-interpolated directions, one Δω per level."""
    d, peak = fitter.domain, fitter.peak
    out = []
    flux = 0.0
    if peak <= 0:
        return out
    nodes = fitter.nodes
    r_nodes = fitter.node_values.astype(np.float64).copy()
    for ell in range(int(levels or 5)):
        alpha = math.radians(alpha0_deg) / 2 ** ell
        omp = sphere.one_minus_cos(alpha)
        centres = fitter.lattice(alpha / 2.0)
        if len(centres) == 0:
            continue
        residual = fitter.sample(centres) - sphere.evaluate_levels(d, out, centres)
        k_max = 3.0 / (2.0 * np.pi * omp)            # K(p, 1)
        coef = _flux_coefficients(d, centres, alpha, omp)
        pn, cn, kn = sphere.level_matrix(d, nodes, centres, omp)
        g = np.bincount(pn, residual[cn] * k_max * kn, minlength=len(nodes))      # G_j / Δω
        if delta_omega == "flux":
            denom = float((residual * k_max) @ coef)
            dw = (fitter.flux_target - flux) / denom if abs(denom) > 1e-30 else 0.0
        else:
            gg = float(g @ g)
            dw = float(r_nodes @ g) / gg if gg > 0 else 0.0
        weight = residual * k_max * dw
        lv = Level(alpha, omp, centres, weight, coef)
        out.append(lv)
        flux += float(coef @ weight)
        r_nodes -= g * dw
        err = float(np.max(np.abs(r_nodes))) / peak
        lv.stats = {"level": ell, "alpha_deg": math.degrees(alpha), "kernels": len(centres),
                    "delta_omega_sr": dw, "max_error": err,
                    "flux_error": flux / fitter.flux_target - 1.0 if fitter.flux_target > 0 else 0.0}
        if progress:
            progress(lv.stats)
        if tolerance and err <= tolerance:
            break
    return out


def reconstruct(model, levels=None, tolerance=0.008, mode="kernel", method="lsq", delta_omega="lsq",
                resolution="auto", progress=None, **options):
    """Reconstruct the photometric solid of a ``Photometry``.

    levels: maximum number of levels (default: 9 for ``lsq``, as many as the
        tolerance needs; 5 for ``published``).
    tolerance: stop once every measured direction is within this fraction of the peak.
    mode: ``"kernel"`` evaluates the kernel sum; ``"baked"`` evaluates a bilinear
        table of it with ``resolution`` = (n_theta, n_phi) nodes, or ``"auto"``
        (a step of a third of the finest kernel support).
    method: ``"lsq"`` or ``"published"``; delta_omega (published): ``"lsq"`` or ``"flux"``.
    """
    from .solid import Solid
    if mode not in ("kernel", "baked"):
        raise ValueError(f"unknown reconstruction mode {mode!r} (expected 'kernel' or 'baked')")
    start = time.perf_counter()
    domain = Domain(model, model.detected_symmetry(), trim=method == "lsq")
    fitter = Fitter(model, domain)
    if method == "lsq":
        lv = fit_lsq(fitter, levels=levels, tolerance=tolerance, progress=progress, **options)
    elif method == "published":
        lv = fit_published(fitter, levels=5 if levels is None else levels, delta_omega=delta_omega,
                           progress=progress, **options)
    else:
        raise ValueError(f"unknown reconstruction method {method!r} (expected 'lsq' or 'published')")
    fit_time = time.perf_counter() - start
    solid = Solid(model, domain, lv, method=method, fit_time=fit_time, nodes=fitter.nodes,
                  node_values=fitter.node_values)
    if mode == "baked":
        solid = solid.baked(resolution)
    return solid
