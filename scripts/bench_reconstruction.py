"""Accuracy against time for the ways of turning a measured candela grid into I(ω).

    python scripts/bench_reconstruction.py [--files A.ies B.ldt ...] [--out out/bench_reconstruction]

For each file and each method: fit time, evaluation time per million directions in Dr.Jit
(LLVM, after warm-up), leave-one-out error (every other interior vertical angle held out,
predicted from the rest, max and RMS in % of the peak), deviation from the bilinear
(pre-interpolated) model at 100 000 random directions (max and 99th percentile, % of the peak),
overshoot (largest value / the file's peak), flux error of the evaluated function (numerical
quadrature against the zonal flux of the full grid) and memory. Methods: nearest,
bilinear, bicubic (Catmull-Rom) on the grid; single-level kernels at several supports; the
hierarchy at 1-5 levels (least-squares and published weights); the baked table at several
resolutions; least-squares real spherical harmonics at several orders.
Writes CSV, JSON and a PNG plot.
"""

import argparse
import csv
import dataclasses
import json
import math
import os
import time

import numpy as np

import photometry
from photometry import sphere

HERE = os.path.dirname(os.path.abspath(__file__))
REAL = os.path.join(HERE, "..", "..", "shared", "photometry", "real")
DEFAULT_FILES = ["cu-calc__3.IES", "luxcore__ASA_15M_R2.ies", "eulumdat-rs__ITALO_1_5P5_S05_3.140-3M.IES",
                 "eulumdat-luminance__sample_06.ldt"]


# -- grid interpolants on the canonical (θ, φ) grid, numpy and Dr.Jit alike ----------------
class GridInterp:
    """Nearest / bilinear / Catmull-Rom on the (uniformly resampled) canonical grid."""

    def __init__(self, model, kind):
        self.model, self.kind = model, kind
        step_t = float(np.min(np.diff(model.theta_deg)))
        step_p = float(np.min(np.diff(model.phi_deg))) if len(model.phi_deg) > 1 else 360.0
        self.t0, self.p0 = float(model.theta_deg[0]), float(model.phi_deg[0])
        nt = int(round((model.theta_deg[-1] - self.t0) / step_t)) + 1
        n_p = int(round((model.phi_deg[-1] - self.p0) / step_p)) + 1
        self.st, self.sp = (model.theta_deg[-1] - self.t0) / max(nt - 1, 1), (model.phi_deg[-1] - self.p0) / max(n_p - 1, 1)
        T, P = np.meshgrid(self.t0 + self.st * np.arange(nt), self.p0 + self.sp * np.arange(n_p), indexing="ij")
        self.table = model.sample_canonical(T, P)          # exact at the nodes of uniform grids
        self.nt, self.np_ = nt, n_p
        self.nbytes = 4 * self.table.size
        self.fit_time = 0.0
        self._dev = None

    def _angles(self, u, xp):
        theta = xp.atan2(xp.sqrt(u[0] * u[0] + u[1] * u[1]), u[2]) * (180.0 / math.pi)
        phi = xp.atan2(u[1], u[0]) * (180.0 / math.pi)
        if self.model.full_azimuth:
            phi = xp.select(phi < 0, phi + 360.0, phi)
        return theta, phi

    def _eval(self, u, xp, gather):
        theta, phi = self._angles(u, xp)
        inside = (theta >= self.t0 - 1e-4) & (theta <= self.t0 + self.st * (self.nt - 1) + 1e-4) & \
                 (phi >= self.p0 - 1e-4) & (phi <= self.p0 + self.sp * (self.np_ - 1) + 1e-4)
        x = xp.clip((theta - self.t0) / self.st, 0.0, self.nt - 1.0)
        y = xp.clip((phi - self.p0) / self.sp, 0.0, self.np_ - 1.0)
        if self.kind == "nearest":
            i, j = xp.round_int(x), xp.round_int(y)
            v = gather(i, j)
        else:
            i = xp.minimum(xp.floor_int(x), self.nt - 2)
            j = xp.minimum(xp.floor_int(y), self.np_ - 2)
            fx, fy = x - i, y - j
            if self.kind == "bilinear":
                v = (1 - fx) * ((1 - fy) * gather(i, j) + fy * gather(i, j + 1)) + \
                    fx * ((1 - fy) * gather(i + 1, j) + fy * gather(i + 1, j + 1))
            else:
                wx, wy = catmull_rom(fx), catmull_rom(fy)
                v = 0.0
                for a in range(4):
                    for b in range(4):
                        v = v + wx[a] * wy[b] * gather(i + a - 1, j + b - 1)
                v = xp.maximum(v, 0.0)
        return xp.select(inside, v, 0.0)

    def evaluate(self, d):
        u = (np.asarray(d, dtype=np.float64) @ self.model.frame).T
        t = self.table

        def gather(i, j):
            return t[np.clip(i, 0, self.nt - 1), np.clip(j, 0, self.np_ - 1)]
        return self._eval(u, NP, gather)

    def evaluate_drjit(self, d):
        import drjit as dr
        from drjit.llvm.ad import Float, UInt32
        if self._dev is None:
            self._dev = Float(self.table.astype(np.float32).ravel())
        F = self.model.frame
        comps = (d.x, d.y, d.z)
        u = [sum(comps[k] * float(F[k][j]) for k in range(3) if F[k][j] != 0.0) for j in range(3)]
        dev, nt, n_p = self._dev, self.nt, self.np_

        def gather(i, j):
            ii = dr.clip(i, 0, nt - 1)
            jj = dr.clip(j, 0, n_p - 1)
            return dr.gather(Float, dev, UInt32(ii) * n_p + UInt32(jj))
        return self._eval(u, DR, gather)


def catmull_rom(t):
    t2, t3 = t * t, t * t * t
    return [0.5 * (-t3 + 2 * t2 - t), 0.5 * (3 * t3 - 5 * t2 + 2), 0.5 * (-3 * t3 + 4 * t2 + t), 0.5 * (t3 - t2)]


class _NP:
    atan2, sqrt, floor = staticmethod(np.arctan2), staticmethod(np.sqrt), staticmethod(np.floor)
    minimum, maximum = staticmethod(np.minimum), staticmethod(np.maximum)
    select, clip = staticmethod(np.where), staticmethod(np.clip)
    round_int = staticmethod(lambda x: np.rint(x).astype(int))
    floor_int = staticmethod(lambda x: np.floor(x).astype(int))


class _DR:
    def __getattr__(self, name):
        import drjit as dr
        from drjit.llvm.ad import Int32
        table = {"round_int": lambda x: Int32(dr.round(x)), "floor_int": lambda x: Int32(dr.floor(x))}
        return table.get(name) or getattr(dr, name)


NP, DR = _NP(), _DR()


# -- spherical harmonics -------------------------------------------------------------------
class SphericalHarmonics:
    """Least-squares real SH of order L on the measured directions (zone-weighted)."""

    def __init__(self, model, order):
        self.model, self.order = model, order
        start = time.perf_counter()
        T, P = np.meshgrid(model.theta_deg, model.phi_deg)
        u = sphere.unit(np.radians(T), np.radians(P)).reshape(-1, 3)
        w = np.sqrt(model.zone_solid_angles().reshape(-1))
        B = sh_basis(u.T, order, NP)
        self.coef = np.linalg.lstsq(B * w[:, None], model.candela.reshape(-1) * w, rcond=None)[0]
        self.fit_time = time.perf_counter() - start
        self.nbytes = 4 * len(self.coef)
        self.domain = photometry.reconstruction.Domain(model, trim=False)

    def evaluate(self, d):
        u = np.asarray(d, dtype=np.float64) @ self.model.frame
        v = np.maximum(sh_basis(u.T, self.order, NP) @ self.coef, 0.0)
        return np.where(self.domain.covered(u), v, 0.0)

    def evaluate_drjit(self, d):
        import drjit as dr
        F = self.model.frame
        comps = (d.x, d.y, d.z)
        u = [sum(comps[k] * float(F[k][j]) for k in range(3) if F[k][j] != 0.0) for j in range(3)]
        basis = sh_basis(u, self.order, DR, as_list=True)
        v = 0.0
        for b, c in zip(basis, self.coef):
            v = dr.fma(b, float(c), v)
        return dr.maximum(v, 0.0)


def sh_basis(u, order, xp, as_list=False):
    """Real orthonormal spherical harmonics up to `order` by the standard recurrences."""
    x, y, z = u[0], u[1], u[2]
    out = []
    # cos(mφ) sinθ^m and sin(mφ) sinθ^m via complex powers of (x + iy)
    cm, sm = [1.0 + 0.0 * z], [0.0 * z]
    for m in range(1, order + 1):
        cm.append(cm[-1] * x - sm[-1] * y)
        sm.append(sm[-1] * x + cm[-1] * y)
    for l in range(order + 1):
        for m in range(-l, l + 1):
            out.append(None)
    idx = lambda l, m: l * l + l + m  # noqa: E731
    for m in range(order + 1):
        # P_m^m / sinθ^m, then upward in l (associated Legendre divided by sinθ^m)
        pmm = float(np.prod(np.arange(1, 2 * m, 2))) * (-1) ** m if m else 1.0
        p_prev, p = None, pmm + 0.0 * z
        for l in range(m, order + 1):
            if l == m + 1:
                p_prev, p = p, z * (2 * m + 1) * p
            elif l > m + 1:
                p_prev, p = p, ((2 * l - 1) * z * p - (l + m - 1) * p_prev) / (l - m)
            k = math.sqrt((2 * l + 1) / (4 * math.pi) * math.factorial(l - m) / math.factorial(l + m))
            if m == 0:
                out[idx(l, 0)] = k * p
            else:
                out[idx(l, m)] = math.sqrt(2) * k * p * cm[m]
                out[idx(l, -m)] = math.sqrt(2) * k * p * sm[m]
    if as_list:
        return out
    return np.stack(out, -1)


# -- the benchmark -------------------------------------------------------------------------
def held_out(model):
    """Model with every other interior vertical angle removed, and the removed (θ, candela)."""
    n = len(model.theta_deg)
    hold = np.zeros(n, dtype=bool)
    hold[1:n - 1:2] = True
    sub = dataclasses.replace(model, theta_deg=model.theta_deg[~hold], candela=model.candela[:, ~hold])
    T, P = np.meshgrid(model.theta_deg[hold], model.phi_deg)
    d = model.canonical_to_local(T, P).reshape(-1, 3)
    return sub, d, model.candela[:, hold].reshape(-1)


def drjit_eval_time(method, n=1_000_000, repeats=3):
    import drjit as dr
    from drjit.llvm.ad import Array3f
    d = sphere.fibonacci(n).astype(np.float32)
    D = Array3f(d[:, 0], d[:, 1], d[:, 2])
    fn = getattr(method, "evaluate_drjit", method.evaluate)
    v = fn(D)
    dr.eval(v)
    dr.sync_thread()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        v = fn(D)
        dr.eval(v)
        dr.sync_thread()
        times.append(time.perf_counter() - start)
    return float(np.median(times)) * 1e6 / n


def numeric_flux(method, n_theta=360):
    th = (np.arange(n_theta) + 0.5) * np.pi / n_theta
    ph = (np.arange(2 * n_theta) + 0.5) * np.pi / n_theta
    T, P = np.meshgrid(th, ph, indexing="ij")
    dw = (np.cos(T - 0.5 * np.pi / n_theta) - np.cos(T + 0.5 * np.pi / n_theta)) * (np.pi / n_theta)
    u = sphere.unit(T, P).reshape(-1, 3)
    return float(method.evaluate(u @ method.model.frame.T) @ dw.reshape(-1))


def model_deviation(method, model, n=100_000, seed=0):
    """(max, 99th percentile) of |method − bilinear model| / peak at n random covered
    directions, and the largest value over the peak there."""
    from photometry.reconstruction import Domain
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(int(1.3 * n), 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d[Domain(model, trim=False).covered(d @ model.frame)][:n]      # the whole measured range
    v = np.asarray(method.evaluate(d), dtype=np.float64)
    dev = np.abs(v - model.evaluate(d)) / model.max_candela
    return float(dev.max()), float(np.percentile(dev, 99)), float(v.max() / model.max_candela)


def methods(model):
    """(family, name, builder) for every method of the benchmark."""
    out = [("grid", k, lambda m, k=k: GridInterp(m, k)) for k in ("nearest", "bilinear", "bicubic")]
    for a in (45.0, 22.5, 11.25, 5.625):
        out.append(("single level", f"kernel a={a:g}deg", lambda m, a=a: m.reconstruct(levels=1, alpha0_deg=a)))
    for k in range(1, 6):
        out.append(("hierarchy lsq", f"lsq {k} levels", lambda m, k=k: m.reconstruct(levels=k, tolerance=0.0)))
    for k in range(1, 6):
        out.append(("hierarchy published", f"published {k} levels",
                    lambda m, k=k: m.reconstruct(method="published", levels=k)))
    out.append(("hierarchy lsq", "lsq auto (default)", lambda m: m.reconstruct()))
    for n in (91, 181, 361, 721):
        out.append(("baked", f"baked {n}x{2 * n - 1}", lambda m, n=n: m.reconstruct(mode="baked", resolution=(n, 2 * n - 1))))
    for order in (4, 8, 12, 16):
        out.append(("spherical harmonics", f"SH order {order}", lambda m, o=order: SphericalHarmonics(m, o)))
    return out


def run_file(path, progress=print):
    full = photometry.load(path)
    sub, d_hold, v_hold = held_out(full)
    peak = full.max_candela
    rows = []
    for family, name, build in methods(full):
        start = time.perf_counter()
        fitted = build(sub)
        fit_time = getattr(fitted, "fit_time", None) or (time.perf_counter() - start)
        loo = np.abs(fitted.evaluate(d_hold) - v_hold) / peak
        whole = build(full)
        flux_err = numeric_flux(whole) / full.flux() - 1.0
        dev_max, dev_p99, over = model_deviation(whole, full)
        rows.append({"file": os.path.basename(path), "family": family, "method": name,
                     "fit_s": fit_time, "eval_us_per_query": drjit_eval_time(whole),
                     "loo_max_pct": 100 * float(loo.max()), "loo_rms_pct": 100 * float(np.sqrt(np.mean(loo ** 2))),
                     "model_dev_max_pct": 100 * dev_max, "model_dev_p99_pct": 100 * dev_p99, "overshoot": over,
                     "flux_err_pct": 100 * flux_err, "memory_bytes": int(getattr(whole, "nbytes", 0))})
        progress(f"  {name:24s} fit {rows[-1]['fit_s']:7.3f} s  eval {rows[-1]['eval_us_per_query'] * 1e3:8.1f} ms/M  "
                 f"LOO max {rows[-1]['loo_max_pct']:6.2f}%  rms {rows[-1]['loo_rms_pct']:5.2f}%  "
                 f"model max {rows[-1]['model_dev_max_pct']:6.2f}% p99 {rows[-1]['model_dev_p99_pct']:5.2f}%  "
                 f"peak x{over:.3f}  flux {rows[-1]['flux_err_pct']:+6.2f}%  {rows[-1]['memory_bytes'] / 1024:7.1f} KB")
    return rows


def plot(rows, out_png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    families = sorted({r["family"] for r in rows})
    for fam, marker in zip(families, "osD^v<>"):
        sel = [r for r in rows if r["family"] == fam]
        axes[0].scatter([r["eval_us_per_query"] * 1e3 for r in sel], [r["loo_rms_pct"] for r in sel], marker=marker, label=fam)
        axes[1].scatter([max(r["fit_s"], 1e-4) for r in sel], [r["loo_rms_pct"] for r in sel], marker=marker, label=fam)
    axes[0].set_xlabel("Dr.Jit LLVM evaluation, ms per million directions")
    axes[1].set_xlabel("fit time, s")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylabel("leave-one-out RMS error, % of peak")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Accuracy against time (" + ", ".join(sorted({r['file'] for r in rows})) + ")", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--files", nargs="*", default=DEFAULT_FILES)
    ap.add_argument("--out", default="out/bench_reconstruction")
    args = ap.parse_args()
    import warnings
    warnings.simplefilter("ignore", photometry.PhotometryWarning)
    rows = []
    for i, name in enumerate(args.files):
        path = name if os.path.exists(name) else os.path.join(REAL, name)
        print(f"[{i + 1}/{len(args.files)}] {os.path.basename(path)}", flush=True)
        rows += run_file(path, progress=lambda s: print(s, flush=True))
    os.makedirs(os.path.dirname(os.path.abspath(args.out)) or ".", exist_ok=True)
    with open(args.out + ".csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with open(args.out + ".json", "w") as f:
        json.dump(rows, f, indent=1)
    plot(rows, args.out + ".png")
    print(f"wrote {args.out}.csv, .json, .png")


if __name__ == "__main__":
    main()
