"""Where a light-tree sample's time goes: ``photometric_array.sample_direction`` alone (no render),
2²⁰ random floor points under 256 troffers on a 1 m grid 3 m up, for uniform selection, the tree
at leaf sizes 1 (a descent of 8 levels and no choice in the leaf) to 64 (2 levels, a choice
among 64) and the exact O(N) choice; the best of 3 timed calls after a first.

    python scripts/bench_tree_cost.py [--out docs/bench_tree_cost.json]

From the leaf sizes: the cost of one level of descent (two node importances) and of one
candidate in a leaf (its exact weight: one candela lookup).
"""

import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import os
import time

import numpy as np

from _common import mitsuba, write_json

HERE = os.path.dirname(os.path.abspath(__file__))
TROFFER = os.path.join(HERE, "..", "scenes", "luminaires", "troffer.ies")
CASES = [("uniform", 16), ("grid", 16), ("tree", 1), ("tree", 4), ("tree", 16), ("tree", 64), ("exact", 16)]
PANEL_CASES = [("uniform", 8), ("grid", 8), ("tree", 8)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="docs/bench_tree_cost.json")
    args = ap.parse_args()
    mi, dr = mitsuba()
    T = mi.ScalarTransform4f
    n = 1 << 20
    rng = np.random.default_rng(0)
    it = dr.zeros(mi.SurfaceInteraction3f, n)
    it.p = mi.Point3f(*[mi.Float(rng.uniform(-2, 18, n).astype(np.float32)) for _ in range(2)], 0.0)
    it.n = mi.Normal3f(0, 0, 1)
    u = mi.Point2f(*[mi.Float(rng.random(n).astype(np.float32)) for _ in range(2)])
    rows = []
    for selection, cluster in CASES:
        members = {f"l{i}": {"type": "photometric_point", "filename": TROFFER,
                             "to_world": T().translate([float(i % 16), float(i // 16), 3.0]).rotate([1, 0, 0], 180)}
                   for i in range(256)}
        array = mi.load_dict({"type": "photometric_array", "selection": selection, "cluster": cluster,
                              **members})
        times = []
        for _ in range(4):
            start = time.perf_counter()
            dr.eval(array.sample_direction(it, u, True))
            dr.sync_thread()
            times.append(time.perf_counter() - start)
        rows.append({"selection": selection, "cluster": cluster, "ns_per_sample": 1e9 * min(times[1:]) / n})
        print(f"{selection:8s} leaves of {min(cluster, 64):3d}: {rows[-1]['ns_per_sample']:7.1f} ns a sample", flush=True)
    rows += panels(mi, dr, T, it, u)
    write_json(args.out, rows)


def best_of(dr, call, n):
    times = []
    for _ in range(4):
        start = time.perf_counter()
        dr.eval(call())
        dr.sync_thread()
        times.append(time.perf_counter() - start)
    return 1e9 * min(times[1:]) / n


def panels(mi, dr, T, it, u):
    """The same for ``photometric_panels`` (256 troffer panels of 0.3 m on the same grid):
    ``sample_direction`` (selection and the panel's bintree) and ``pdf_direction`` (MIS) alone."""
    from emitters.panels import panels_mesh
    out = []
    n = dr.width(it.p)
    poses = [np.array((T().translate([float(i % 16), float(i // 16), 3.0]).rotate([1, 0, 0], 180)
                       @ T().scale(0.15)).matrix) for i in range(256)]
    for selection, cluster in PANEL_CASES:
        scene = mi.load_dict({"type": "scene", "panels": panels_mesh(mi, poses, {
            "type": "photometric_panels", "filename": TROFFER, "selection": selection, "cluster": cluster})})
        em = scene.emitters()[0]
        ds, _ = em.sample_direction(it, u, True)
        dr.eval(ds)
        row = {"light": "panels", "selection": selection, "cluster": cluster,
               "ns_per_sample": best_of(dr, lambda: em.sample_direction(it, u, True), n),
               "ns_per_pdf": best_of(dr, lambda: em.pdf_direction(it, ds, True), n)}
        out.append(row)
        print(f"panels {selection:8s}: {row['ns_per_sample']:7.1f} ns a sample, {row['ns_per_pdf']:7.1f} ns a pdf",
              flush=True)
    return out


if __name__ == "__main__":
    main()
