"""The per-render toll of separate Python luminaires, and where Mitsuba's tracing puts its floor.

    python scripts/bench_toll.py [--n 256] [--res 160] [--spp 48] [--rounds 3] [--out docs/bench_toll.json]

N luminaires on bench_scale's grid (1 m apart, 3 m over a floor, aimed down), ``path`` depth 3,
each configuration in a fresh process, steady render time (the median of 3 renders after a first),
medians over ``--rounds`` fresh processes, against N built-in ``point`` lights in the same run:

- ``point``: Mitsuba's own (C++: its sample_direction is traced once for all instances);
- ``minimal``: the least a Python emitter can be, an isotropic point whose sample_direction is
  a handful of Dr.Jit operations: what Mitsuba charges for tracing N Python instances (Dr.Jit
  traces every registered instance of a call's domain, each through Python, in every render);
- ``photometric_point`` isotropic (no file), with bench_scale's troffer file (C-planes: the
  octahedral map's lookup) and with the bundled spot (rotationally symmetric: the meridian's).

The difference between ``minimal`` and ``point`` is the floor no Python emitter goes below; the
rest of ``photometric_point``'s toll is its own code.
"""

import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import json
import os
import subprocess
import sys

import numpy as np

from _common import grid_scene, mitsuba

HERE = os.path.dirname(os.path.abspath(__file__))
TROFFER = os.path.join(HERE, "..", "scenes", "luminaires", "troffer.ies")
SPOT = os.path.join(HERE, "..", "scenes", "luminaires", "spot.ies")
LIGHTS = ("point", "minimal", "photometric_point_isotropic", "photometric_point", "photometric_point_rotational")


def minimal_emitter(mi, dr):
    """An isotropic point light of 200 cd in the fewest Dr.Jit operations."""
    class Minimal(mi.Emitter):
        def __init__(self, props):
            mi.Emitter.__init__(self, props)
            self.m_flags = mi.EmitterFlags.DeltaPosition
            self.p = mi.Point3f(props.get("position", mi.ScalarPoint3f(0.0)))
            dr.make_opaque(self.p)

        def sample_direction(self, it, sample, active=True):
            ds = dr.zeros(mi.DirectionSample3f)
            d = self.p - it.p
            dist2 = dr.squared_norm(d)
            ds.p, ds.dist, ds.pdf, ds.delta = self.p, dr.sqrt(dist2), 1.0, True
            ds.d = mi.Vector3f(d) * dr.rsqrt(dist2)
            ds.emitter = mi.EmitterPtr(self)
            return ds, mi.Spectrum(200.0) / dist2

        def eval_direction(self, it, ds, active=True):
            return mi.Spectrum(200.0) / dr.squared_norm(self.p - it.p)

        def pdf_direction(self, it, ds, active=True):
            return mi.Float(0.0)

        def eval(self, si, active=True):
            return mi.Spectrum(0.0)

        def sample_ray(self, time, sample1, sample2, sample3, active=True):
            return dr.zeros(mi.Ray3f), mi.Spectrum(0.0)

        def sample_wavelengths(self, si, sample, active=True):
            return dr.zeros(mi.Wavelength), mi.Spectrum(0.0)

        def sample_position(self, time, sample, active=True):
            return dr.zeros(mi.PositionSample3f), mi.Float(0.0)

        def pdf_position(self, ps, active=True):
            return mi.Float(0.0)

        def traverse(self, callback):
            pass

        def to_string(self):
            return "Minimal[]"
    mi.register_emitter("minimal_point", lambda props: Minimal(props))


def scene(mi, n, light, res, spp):
    T = mi.ScalarTransform4f
    out, side = grid_scene(mi, n, res, spp)
    for i in range(n):
        xyz = [float(i % side), float(i // side), 3.0]
        pose = T().translate(xyz).rotate([1, 0, 0], 180)
        out[f"l{i}"] = {"point": {"type": "point", "position": xyz, "intensity": 200.0},
                        "minimal": {"type": "minimal_point", "position": xyz},
                        "photometric_point_isotropic": {"type": "photometric_point", "intensity": 200.0,
                                                        "to_world": pose},
                        "photometric_point": {"type": "photometric_point", "filename": TROFFER, "to_world": pose},
                        "photometric_point_rotational": {"type": "photometric_point", "filename": SPOT,
                                                         "to_world": pose}}[light]
    return mi.load_dict(out)


def child(n, light, res, spp):
    import time
    mi, dr = mitsuba()
    minimal_emitter(mi, dr)
    s = scene(mi, n, light, res, spp)

    def timed():
        t = time.perf_counter()
        dr.eval(mi.render(s, seed=1))
        dr.sync_thread()
        return time.perf_counter() - t
    first = timed()
    return {"n": n, "light": light, "first_s": first, "steady_s": sorted(timed() for _ in range(3))[1]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--res", type=int, default=160)
    ap.add_argument("--spp", type=int, default=48)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default="docs/bench_toll.json")
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        n, light, res, spp = args.child
        print(json.dumps(child(int(n), light, int(res), int(spp))))
        return
    runs = {light: [] for light in LIGHTS}
    for _ in range(args.rounds):
        for light in LIGHTS:
            run = subprocess.run([sys.executable, __file__, "--child", str(args.n), light, str(args.res), str(args.spp)],
                                 capture_output=True, text=True, timeout=1800)
            if run.returncode != 0:
                raise SystemExit(run.stderr[-2000:])
            runs[light].append(json.loads(run.stdout.strip().splitlines()[-1]))
    base = {k: float(np.median([r[k] for r in runs["point"]])) for k in ("first_s", "steady_s")}
    rows = []
    for light, done in runs.items():
        row = {"light": light, "n": args.n, "res": args.res, "spp": args.spp, "rounds": args.rounds}
        for key in ("first_s", "steady_s"):
            row[key] = float(np.median([r[key] for r in done]))
            row[key.replace("_s", "_ratio")] = row[key] / base[key]
        rows.append(row)
        print(f"{light:28s} first {row['first_s']:.3f} s ({row['first_ratio']:.2f}×), steady {row['steady_s']:.3f} s "
              f"({row['steady_ratio']:.2f}×), toll {1000 * (row['steady_s'] - base['steady_s']) / args.n:.2f} ms "
              "per luminaire", flush=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
