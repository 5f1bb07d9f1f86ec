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
import time
import xml.etree.ElementTree as ET

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.join(HERE, "..", "scenes")
NAMES = ["office_photometric.xml", "office_lambert.xml", "street_photometric.xml", "street_lambert.xml"]


def as_array(path, out, selection, cluster=16):
    """The scene with every top-level photometric_point moved into one photometric_array."""
    import re
    with open(path, encoding="utf-8") as f:
        text = re.sub(r"<!--(.*?)-->", "", f.read(), flags=re.S)
    root = ET.fromstring(text)
    array = ET.Element("emitter", type="photometric_array", id="lamps")
    ET.SubElement(array, "string", name="selection", value=selection)
    ET.SubElement(array, "integer", name="cluster", value=str(cluster))
    for e in [e for e in root if e.tag == "emitter" and e.get("type") == "photometric_point"]:
        root.remove(e)
        array.append(e)
    root.append(array)
    root.insert(0, ET.Element("path", value=os.path.dirname(os.path.abspath(path))))
    ET.ElementTree(root).write(out, encoding="unicode")
    return out


def hall(out, side=16):
    """A hall of side² high-bays of four files (troffer, batwing, wall-washer, road, in turn) 4 m
    apart, 8 m over the floor, between rows of 6 m racks; a camera looking down an aisle."""
    lum = os.path.join(SCENES, "luminaires")
    files = ["troffer", "batwing", "wallwasher", "road"]
    size = 4.0 * side
    parts = ['<scene version="3.0.0">', '<default name="res" value="96"/>',
             '<integrator type="path"><integer name="max_depth" value="3"/></integrator>',
             f'<sensor type="perspective"><float name="fov" value="60"/><transform name="to_world">'
             f'<lookat origin="{size / 2 + 2}, -4, 5" target="{size / 2 + 2}, {size / 2}, 1" up="0, 0, 1"/></transform>'
             '<sampler type="independent"><integer name="sample_count" value="16"/></sampler>'
             '<film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film></sensor>',
             f'<shape type="rectangle"><transform name="to_world"><scale value="{size / 2 + 4}"/>'
             f'<translate x="{size / 2}" y="{size / 2}"/></transform><bsdf type="diffuse"/></shape>']
    for k in range(side // 2):
        x = 8.0 * k + 1.0
        parts.append(f'<shape type="cube"><transform name="to_world"><scale x="0.6" y="{size / 2 - 2}" z="3"/>'
                     f'<translate x="{x}" y="{size / 2}" z="3"/></transform><bsdf type="diffuse"/></shape>')
    for i in range(side * side):
        x, y = 4.0 * (i % side) + 2.0, 4.0 * (i // side) + 2.0
        parts.append(f'<emitter type="photometric_point" id="bay_{i:03d}"><float name="scale" value="8"/>'
                     f'<string name="filename" value="{os.path.join(lum, files[i % 4])}.ies"/>'
                     f'<transform name="to_world"><rotate x="1" angle="180"/><translate x="{x}" y="{y}" z="8"/>'
                     '</transform></emitter>')
    parts.append("</scene>")
    with open(out, "w") as f:
        f.write("\n".join(parts))
    return out


def timed_render(mi, scene, integrator, spp, seed):
    mi.render(scene, integrator=integrator, spp=spp, seed=seed + 1000)       # warm-up: compile
    start = time.perf_counter()
    img = np.array(mi.render(scene, integrator=integrator, spp=spp, seed=seed), dtype=np.float64)
    return img, time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", type=int, default=96)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--scenes", nargs="+", default=NAMES)
    ap.add_argument("--cluster", type=int, default=16, help="the tree's leaf size")
    ap.add_argument("--out", default="docs/bench_selection.json")
    args = ap.parse_args()
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    import emitters
    emitters.register()
    from emitters.common import LUMA
    direct = mi.load_dict({"type": "direct", "hide_emitters": True})
    exact = mi.load_dict({"type": "photometric_direct", "hide_emitters": True})
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes:
            path = hall(os.path.join(tmp, name)) if name == "hall" else os.path.join(SCENES, name)
            scenes = {"separate": mi.load_file(path, res=args.res)}
            for selection in ("tree", "exact"):
                scenes[selection] = mi.load_file(as_array(path, os.path.join(tmp, f"{selection}_{name}"), selection,
                                                          args.cluster), res=args.res)
            row = {"scene": name, "luminaires": len(scenes["separate"].emitters()), "res": args.res, "spp": args.spp}
            for kind, scene in scenes.items():
                mse, seconds, diffs = [], [], []
                for seed in range(args.seeds):
                    img, t = timed_render(mi, scene, direct, args.spp, seed)
                    ref = np.array(mi.render(scene, integrator=exact, spp=args.spp, seed=seed), dtype=np.float64)
                    y, y_ref = img[..., :3] @ LUMA, ref[..., :3] @ LUMA
                    mse.append(float(((y - y_ref) ** 2).mean()) / max(float((y_ref ** 2).mean()), 1e-30))
                    seconds.append(t)
                    diffs.append(float(y.mean() / y_ref.mean() - 1.0))
                row[kind] = {"relative_mse": float(np.mean(mse)), "seconds": float(np.median(seconds)),
                             "bias": float(np.mean(diffs)), "bias_se": float(np.std(diffs, ddof=1) / np.sqrt(len(diffs)))}
            s = row["separate"]
            for selection in ("tree", "exact"):
                a = row[selection]
                row[f"gain_{selection}"] = (s["relative_mse"] * s["seconds"]) / (a["relative_mse"] * a["seconds"])
            rows.append(row)
            print(f"{name}: {row['luminaires']} luminaires; separate rel. MSE {s['relative_mse']:.3g} in {s['seconds']:.2f} s, "
                  + "; ".join(f"{k} {row[k]['relative_mse']:.3g} in {row[k]['seconds']:.2f} s, equal-time gain "
                              f"{row['gain_' + k]:.1f}x, bias {100 * row[k]['bias']:+.2f} % ± {100 * row[k]['bias_se']:.2f} %"
                              for k in ("tree", "exact")), flush=True)
    with open(args.out, "w") as f:
        json.dump(rows, f, indent=1)
    print("| scene | luminaires | separate: rel. MSE, time (s) | tree: rel. MSE, time (s) | exact: rel. MSE, time (s) "
          "| equal-time MSE gain: tree; exact | mean − exact image (%): tree; exact |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        s, t, e = r["separate"], r["tree"], r["exact"]
        print(f"| {r['scene']} | {r['luminaires']} | {s['relative_mse']:.3g}, {s['seconds']:.2f} | {t['relative_mse']:.3g}, "
              f"{t['seconds']:.2f} | {e['relative_mse']:.3g}, {e['seconds']:.2f} | {r['gain_tree']:.1f}×; {r['gain_exact']:.1f}× "
              f"| {100 * t['bias']:+.2f} ± {100 * t['bias_se']:.2f}; {100 * e['bias']:+.2f} ± {100 * e['bias_se']:.2f} |")


if __name__ == "__main__":
    main()
