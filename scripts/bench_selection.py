"""Light selection in many-luminaire scenes: N separate luminaires (Mitsuba picks one uniformly per
light sample) against one ``photometric_array`` of the same luminaires (picked by importance:
through its light tree, and by the exact O(N) choice), at equal time.

    python scripts/bench_selection.py [--res 96] [--spp 16] [--seeds 4] [--scenes ... hall] [--out docs/bench_selection.json]

For the office and the street, photometric and Lambertian, and ``hall`` (256 high-bays of four
files, generated): Mitsuba's ``direct`` integrator renders
both versions at the same spp and seeds; the error is measured against ``photometric_direct``'s
noise-free image at the same seed and spp (the same pixel positions, so only the light sampling
differs). Equal-time MSE: each MSE times the render time (MSE falls as 1/spp, so MSE × time is
what a fixed time budget buys); the gain is separate / array. Unbiasedness: the mean difference
over the seeds with its standard error. Every render is timed after a warm-up of the same kernel.
"""

import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import json
import os
import tempfile

import numpy as np

from _common import as_array, hall, mitsuba, relative_mse, timed_render


HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.join(HERE, "..", "scenes")
NAMES = ["office_photometric.xml", "office_lambert.xml", "street_photometric.xml", "street_lambert.xml"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", type=int, default=96)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--scenes", nargs="+", default=NAMES)
    ap.add_argument("--cluster", type=int, default=16, help="the tree's leaf size")
    ap.add_argument("--selections", nargs="+", default=["grid", "tree", "exact"])
    ap.add_argument("--out", default="docs/bench_selection.json")
    args = ap.parse_args()
    mi, _ = mitsuba()
    LUMA = np.array(photometry.LUMA)
    direct = mi.load_dict({"type": "direct", "hide_emitters": True})
    exact = mi.load_dict({"type": "photometric_direct", "hide_emitters": True})
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes:
            path = hall(os.path.join(tmp, name)) if name == "hall" else os.path.join(SCENES, name)
            scenes = {"separate": mi.load_file(path, res=args.res)}
            for selection in args.selections:
                scenes[selection] = mi.load_file(as_array(path, os.path.join(tmp, f"{selection}_{name}"), selection,
                                                          args.cluster), res=args.res)
            row = {"scene": name, "luminaires": len(scenes["separate"].emitters()), "res": args.res, "spp": args.spp}
            for kind, scene in scenes.items():
                mse, seconds, diffs = [], [], []
                for seed in range(args.seeds):
                    img, t = timed_render(mi, scene, direct, args.spp, seed)
                    ref = np.array(mi.render(scene, integrator=exact, spp=args.spp, seed=seed), dtype=np.float64)
                    y, y_ref = img[..., :3] @ LUMA, ref[..., :3] @ LUMA
                    mse.append(relative_mse(y, y_ref))
                    seconds.append(t)
                    diffs.append(float(y.mean() / y_ref.mean() - 1.0))
                row[kind] = {"relative_mse": float(np.mean(mse)), "seconds": float(np.median(seconds)),
                             "bias": float(np.mean(diffs)), "bias_se": float(np.std(diffs, ddof=1) / np.sqrt(len(diffs)))}
            s = row["separate"]
            for selection in args.selections:
                a = row[selection]
                row[f"gain_{selection}"] = (s["relative_mse"] * s["seconds"]) / (a["relative_mse"] * a["seconds"])
            rows.append(row)
            print(f"{name}: {row['luminaires']} luminaires; separate rel. MSE {s['relative_mse']:.3g} in {s['seconds']:.2f} s, "
                  + "; ".join(f"{k} {row[k]['relative_mse']:.3g} in {row[k]['seconds']:.2f} s, equal-time gain "
                              f"{row['gain_' + k]:.1f}x, bias {100 * row[k]['bias']:+.2f} % ± {100 * row[k]['bias_se']:.2f} %"
                              for k in args.selections), flush=True)
    with open(args.out, "w") as f:
        json.dump(rows, f, indent=1)
    print("| scene | luminaires | separate: rel. MSE, time (s) | " + " | ".join(f"{k}: rel. MSE, time (s)" for k in args.selections)
          + " | equal-time MSE gain: " + "; ".join(args.selections) + " | mean − exact image (%): "
          + "; ".join(args.selections) + " |")
    print("|---|---|---|" + "---|" * len(args.selections) + "---|---|")
    for r in rows:
        s = r["separate"]
        print(f"| {r['scene']} | {r['luminaires']} | {s['relative_mse']:.3g}, {s['seconds']:.2f} | "
              + " | ".join(f"{r[k]['relative_mse']:.3g}, {r[k]['seconds']:.2f}" for k in args.selections) + " | "
              + "; ".join(f"{r['gain_' + k]:.1f}×" for k in args.selections) + " | "
              + "; ".join(f"{100 * r[k]['bias']:+.2f} ± {100 * r[k]['bias_se']:.2f}" for k in args.selections) + " |")

if __name__ == "__main__":
    main()
