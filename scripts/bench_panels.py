"""Area luminaires in many-luminaire scenes: N separate ``photometric_area`` rectangles (Mitsuba picks
one emitter uniformly per light sample) against the same rectangles as ``photometric_panels`` meshes
(one per file: the light tree's choice, and the uniform one), at equal time.

    python scripts/bench_panels.py [--res 96] [--spp 16] [--seeds 4] [--scenes office street hall]
                                   [--out docs/bench_panels.json]

The office, the street and the 256-luminaire ``hall`` of ``bench_selection.py``, and the
Lambertian office and street, every point luminaire replaced by a rectangle of its file's size (troffer 0.6 × 0.6 m, wall-washer and
downlight 0.2 × 0.2 m, road lantern 0.6 × 0.3 m) in its pose, with its scale (the Lambertian
ones: radiance I/A, and also as Mitsuba's own ``area`` lights of that radiance). Mitsuba's ``direct``
integrator (one emitter and one BSDF sample, MIS) renders every version at the same spp and
seeds; the error is measured against the tree's image at ``--ref`` times the spp (its own
unbiasedness is tested in tests/test_panels.py). Equal-time MSE: MSE × render time, the gain
separate / panels. Every render is timed after a warm-up of the same kernel.
"""

import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import json
import os
import re
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

from _common import add_selection, hall, mitsuba, relative_mse, timed_render, write_scene

SELECTIONS = ("grid", "tree", "uniform")


HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.join(HERE, "..", "scenes")
SIZES = {"troffer": (0.3, 0.3), "wallwasher": (0.1, 0.1), "spot": (0.1, 0.1), "road": (0.3, 0.15),
         "batwing": (0.3, 0.3)}          # half sizes (m) by file name
KINDS = {"troffer": "troffer", "washer": "wallwasher", "downlight": "spot", "pole": "road", "bay": "troffer"}


def _size(emitter, defaults):
    """Half sizes of a luminaire's rectangle: by its file, or for an isotropic one by its id."""
    names = [c.get("value") for c in emitter if c.get("name") == "filename"]
    if not names:
        return SIZES[KINDS[emitter.get("id").split("_")[0]]]
    name = defaults.get(names[0][1:], names[0]) if names[0].startswith("$") else names[0]
    return SIZES[os.path.splitext(os.path.basename(name))[0]]


def separate_xml(path, out, builtin=False):
    """The scene with every top-level photometric_point replaced by a photometric_area rectangle
    (isotropic points: Lambertian rectangles of the same nadir intensity, radiance I/A; with
    ``builtin``, Mitsuba's ``area`` lights of that radiance)."""
    with open(path, encoding="utf-8") as f:
        root = ET.fromstring(re.sub(r"<!--(.*?)-->", "", f.read(), flags=re.S))
    defaults = {d.get("name"): d.get("value") for d in root if d.tag == "default"}
    for e in [e for e in root if e.tag == "emitter" and e.get("type") == "photometric_point"]:
        sx, sy = _size(e, defaults)
        shape = ET.Element("shape", type="rectangle", id=e.get("id"))
        transform = ET.SubElement(shape, "transform", name="to_world")
        ET.SubElement(transform, "scale", x=str(sx), y=str(sy), z="1")
        lambertian = not any(c.get("name") == "filename" for c in e)
        emitter = ET.SubElement(shape, "emitter", type="area" if builtin else "photometric_area")
        for child in e:
            if child.tag == "transform":
                transform.extend(list(child))
            elif lambertian and child.get("name") == "intensity":
                ET.SubElement(emitter, "float", name="radiance", value=f"{float(child.get('value')) / (4 * sx * sy):g}")
            elif not builtin:
                emitter.append(child)
        root.remove(e)
        root.append(shape)
    return write_scene(root, path, out)


def panels_xml(mi, separate, out, selection, cluster):
    """The separate rectangles as one photometric_panels mesh (a PLY) per file and colour."""
    from emitters.panels import write_panels_ply
    scene = mi.load_file(separate)
    params = mi.traverse(scene)
    root = ET.parse(separate).getroot()
    groups = {}
    for shape in [s for s in root if s.tag == "shape" and s.find("emitter") is not None
                  and s.find("emitter").get("type") == "photometric_area"]:
        emitter = shape.find("emitter")
        values = {c.get("name"): c.get("value") for c in emitter if c.tag != "rgb"}
        scale = float(values.pop("scale", 1.0))
        key = tuple(sorted((k, v) for k, v in values.items() if k != "intensity")) + \
            (ET.tostring(emitter.find("*[@name='intensity']")) if emitter.find("*[@name='intensity']") is not None else b"",)
        matrix = np.array(params[f"{shape.get('id')}.to_world"].matrix, dtype=np.float64).reshape(4, 4)
        groups.setdefault(key, (emitter, [], []))[1].append(matrix)
        groups[key][2].append(scale)
        root.remove(shape)
    for k, (emitter, matrices, scales) in enumerate(groups.values()):
        ply = f"{out}_{k}.ply"
        write_panels_ply(ply, matrices)
        shape = ET.SubElement(root, "shape", type="ply", id=f"panels_{k}")
        ET.SubElement(shape, "string", name="filename", value=ply)
        new = ET.SubElement(shape, "emitter", type="photometric_panels")
        for child in emitter:
            if child.get("name") != "scale":
                new.append(child)
        ET.SubElement(new, "string", name="dimming", value=" ".join(f"{s:g}" for s in scales))
        add_selection(new, selection)
        ET.SubElement(new, "integer", name="cluster", value=str(cluster))
    ET.ElementTree(root).write(out, encoding="unicode")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", type=int, default=96)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--ref", type=int, default=64, help="the reference's spp, in multiples of --spp")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--scenes", nargs="+", default=["office", "street", "hall", "office_lambert", "street_lambert"])
    ap.add_argument("--cluster", type=int, default=8, help="the tree's leaf size")
    ap.add_argument("--selections", nargs="+", default=list(SELECTIONS),
                    help="of the panels: grid, gridK (K leading panels by exact weight), tree, uniform")
    ap.add_argument("--out", default="docs/bench_panels.json")
    args = ap.parse_args()
    selections = args.selections + [] if "tree" in args.selections else args.selections + ["tree"]   # the reference
    mi, _ = mitsuba()
    LUMA = np.array(photometry.LUMA)
    direct = mi.load_dict({"type": "direct", "hide_emitters": True})
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes:
            source = hall(os.path.join(tmp, "hall.xml")) if name == "hall" else \
                os.path.join(SCENES, f"{name}.xml" if name.endswith("_lambert") else f"{name}_photometric.xml")
            separate = separate_xml(source, os.path.join(tmp, f"separate_{name}.xml"))
            scenes = {"separate": mi.load_file(separate, res=args.res)}
            if name.endswith("_lambert"):
                scenes["builtin"] = mi.load_file(separate_xml(source, os.path.join(tmp, f"builtin_{name}.xml"), True),
                                                 res=args.res)
            for selection in selections:
                scenes[selection] = mi.load_file(panels_xml(mi, separate, os.path.join(tmp, f"{selection}_{name}.xml"),
                                                            selection, args.cluster), res=args.res)
            ref = np.array(mi.render(scenes["tree"], integrator=direct, spp=args.spp * args.ref, seed=99))
            y_ref = ref[..., :3] @ LUMA
            row = {"scene": name, "luminaires": len(scenes["separate"].emitters()), "res": args.res, "spp": args.spp,
                   "ref_spp": args.spp * args.ref, "cluster": args.cluster}
            for kind, scene in scenes.items():
                mse, seconds, diffs = [], [], []
                for seed in range(args.seeds):
                    img, t = timed_render(mi, scene, direct, args.spp, seed)
                    y = img[..., :3] @ LUMA
                    mse.append(relative_mse(y, y_ref))
                    seconds.append(t)
                    diffs.append(float(y.mean() / y_ref.mean() - 1.0))
                row[kind] = {"relative_mse": float(np.mean(mse)), "seconds": float(np.median(seconds)),
                             "bias": float(np.mean(diffs)), "bias_se": float(np.std(diffs, ddof=1) / np.sqrt(len(diffs)))}
            s = row["separate"]
            for kind in selections:
                a = row[kind]
                row[f"gain_{kind}"] = (s["relative_mse"] * s["seconds"]) / (a["relative_mse"] * a["seconds"])
                if "builtin" in row:
                    b = row["builtin"]
                    row[f"gain_{kind}_builtin"] = (b["relative_mse"] * b["seconds"]) / (a["relative_mse"] * a["seconds"])
            rows.append(row)
            print(f"{name}: {row['luminaires']} luminaires; separate rel. MSE {s['relative_mse']:.3g} in "
                  f"{s['seconds']:.2f} s; " + "; ".join(
                      f"{k} {row[k]['relative_mse']:.3g} in {row[k]['seconds']:.2f} s, equal-time gain "
                      f"{row['gain_' + k]:.1f}x, mean {100 * row[k]['bias']:+.2f} % ± {100 * row[k]['bias_se']:.2f} %"
                      for k in selections), flush=True)
    with open(args.out, "w") as f:
        json.dump(rows, f, indent=1)
    print(table(rows, selections))


def table(rows, selections=SELECTIONS):
    lines = ["| scene | luminaires | Mitsuba area: rel. MSE, time (s) | separate photometric_area | "
             + " | ".join(f"panels, {k}" for k in selections) + " | equal-time MSE gain of " + "; ".join(selections)
             + " (against separate; against Mitsuba area) | mean − reference (%): separate; " + "; ".join(selections)
             + " |", "|---|---|---|---|" + "---|" * len(selections) + "---|---|"]
    for r in rows:
        cell = lambda k: f"{r[k]['relative_mse']:.3g}, {r[k]['seconds']:.2f}" if k in r else "–"     # noqa: E731
        gains = "; ".join(f"{r['gain_' + k]:.1f}×" for k in selections)
        if "builtin" in r:
            gains += " (" + "; ".join(f"{r['gain_' + k + '_builtin']:.1f}×" for k in selections) + ")"
        lines.append(f"| {r['scene']} | {r['luminaires']} | {cell('builtin')} | {cell('separate')} | "
                     + " | ".join(cell(k) for k in selections) + f" | {gains} | " + "; ".join(
                         f"{100 * r[k]['bias']:+.2f} ± {100 * r[k]['bias_se']:.2f}" for k in ["separate"] + list(selections))
                     + " |")
    return "\n".join(lines)

if __name__ == "__main__":
    main()
