"""One luminaire: render time of ``photometric_point`` against Mitsuba's ``point`` on three scenes,
with a ``point``/``point`` control and Mitsuba's textured ``spot`` (monochrome and RGB texture,
``--texture`` texels a side: 64 by default; the photometric luminaire reads an octahedral table of
362² (troffer) or 1442² (the roadway file) texels) for scale, interleaved runs in one process;
prints and writes the median ratios.

    python scripts/bench_one.py [--spp 64] [--runs 9] [--res 320] [--out docs/bench_one.json]

Scenes: ``point`` (scripts/bench_point.py's floor, wall and sphere under a real roadway file),
``grazing`` (a luminaire 0.6 m over a large floor with boxes, most of the floor lit at grazing
angles), ``office`` (scenes/office_photometric.xml with one troffer left). ``path`` depth 3.
"""

import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import json
import os
import statistics
import tempfile
import time
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.join(HERE, "..", "scenes")
REAL = os.path.join(HERE, "..", "..", "shared", "photometry", "real",
                    "eulumdat-rs__OutdoorRoadway_IES_OS_8988-2022_03_AM01_60W_4000K.ies")
TROFFER = os.path.join(SCENES, "luminaires", "troffer.ies")
KINDS = ("point", "point (control)", "photometric_point", "spot, mono texture", "spot, RGB texture")


def light_xml(kind, at, filename, textures):
    x, y, z = at
    pose = f'<transform name="to_world"><rotate x="1" angle="180"/><translate x="{x}" y="{y}" z="{z}"/></transform>'
    if kind.startswith("point"):
        return f'<emitter type="point"><point name="position" x="{x}" y="{y}" z="{z}"/><float name="intensity" value="300"/></emitter>'
    if kind == "photometric_point":
        return f'<emitter type="photometric_point"><string name="filename" value="{filename}"/>{pose}</emitter>'
    texture = textures["mono" if "mono" in kind else "rgb"]
    return (f'<emitter type="spot"><float name="cutoff_angle" value="80"/><float name="beam_width" value="70"/>'
            f'<texture type="bitmap" name="texture"><string name="filename" value="{texture}"/></texture>{pose}</emitter>')


def shape(kind, transform, extra=""):
    return f'<shape type="{kind}"><transform name="to_world">{transform}</transform><bsdf type="diffuse"/>{extra}</shape>'


def scene_xml(name, kind, textures, res, spp):
    camera = {"point": ("0, -4.2, 2.6", "0, 0.4, 0.6", 55), "grazing": ("0, -7, 2.2", "0, 0, 0", 60)}
    if name == "office":
        root = ET.parse(os.path.join(SCENES, "office_photometric.xml")).getroot()
        for em in root.findall("emitter"):
            root.remove(em)
        for default in root.findall("default"):
            if default.get("name") in ("res", "spp"):
                default.set("value", str(res if default.get("name") == "res" else spp))
        root.append(ET.fromstring(light_xml(kind, (1.0, 1.0, 2.75), TROFFER, textures)))
        return ET.tostring(root, encoding="unicode")
    origin, target, fov = camera[name]
    parts = ['<integrator type="path"><integer name="max_depth" value="3"/></integrator>',
             f'<sensor type="perspective"><float name="fov" value="{fov}"/>'
             f'<transform name="to_world"><lookat origin="{origin}" target="{target}" up="0, 0, 1"/></transform>'
             f'<sampler type="independent"><integer name="sample_count" value="{spp}"/></sampler>'
             f'<film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/></film></sensor>']
    if name == "point":
        parts += [shape("rectangle", '<scale value="3"/>'),
                  shape("rectangle", '<scale value="3"/><rotate x="1" angle="90"/><translate y="3" z="3"/>'),
                  '<shape type="sphere"><point name="center" x="-0.9" y="0.3" z="0.45"/><float name="radius" value="0.45"/>'
                  '<bsdf type="diffuse"/></shape>']
        filename, at = (REAL if os.path.exists(REAL) else os.path.join(SCENES, "luminaires", "wallwasher.ies")), (0, 0, 2.2)
    else:
        parts += [shape("rectangle", '<scale value="8"/>')]
        for i, (bx, by, h) in enumerate([(-2.0, 1.0, 0.4), (1.5, 2.0, 0.6), (2.5, -1.5, 0.3), (-1.2, -2.2, 0.5),
                                         (0.6, 0.9, 0.25), (-3.0, -0.4, 0.35)]):
            parts.append(shape("cube", f'<scale x="0.3" y="0.3" z="{h / 2}"/><rotate z="1" angle="{17 * i}"/>'
                                       f'<translate x="{bx}" y="{by}" z="{h / 2}"/>'))
        filename, at = TROFFER, (0, 0, 0.6)
    parts.append(light_xml(kind, at, filename, textures))
    return '<scene version="3.0.0">' + "".join(parts) + "</scene>"


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--runs", type=int, default=9)
    ap.add_argument("--res", type=int, default=320)
    ap.add_argument("--scenes", nargs="+", default=["point", "grazing", "office"])
    ap.add_argument("--texture", type=int, default=64,
                    help="the spot's texture size (the luminaire's own octahedral table: 362 troffer, 1442 roadway)")
    ap.add_argument("--out", default="out/bench_one.json")
    args = ap.parse_args()
    import drjit as dr
    import mitsuba as mi
    import numpy as np
    mi.set_variant("llvm_ad_rgb")
    import emitters
    emitters.register()
    tmp = tempfile.mkdtemp()
    textures = {}
    for key, channels in (("mono", 1), ("rgb", 3)):
        size = args.texture
        yy, xx = np.mgrid[0:size, 0:size] / (size - 1.0)
        value = np.stack([0.5 + 0.5 * np.cos(6 * xx) * np.cos(5 * yy)] * channels, axis=-1).astype(np.float32)
        textures[key] = os.path.join(tmp, f"{key}.exr")
        mi.Bitmap(value).write(textures[key])
    rows = []
    for name in args.scenes:
        scenes = {kind: mi.load_string(scene_xml(name, kind, textures, args.res, args.spp)) for kind in KINDS}

        def timed(kind, seed):
            start = time.perf_counter()
            img = mi.render(scenes[kind], seed=seed)
            dr.eval(img)
            dr.sync_thread()
            return time.perf_counter() - start
        for kind in KINDS:                       # compile everything first
            timed(kind, 0)
        times = {kind: [] for kind in KINDS}
        for run in range(args.runs):
            for kind in KINDS:
                times[kind].append(timed(kind, run + 1))
        base = times["point"]
        for kind in KINDS[1:]:
            ratios = [t / b for t, b in zip(times[kind], base)]
            q = statistics.quantiles(ratios, n=4)
            rows.append({"scene": name, "light": kind, "median_ratio": statistics.median(ratios),
                         "quartiles": [q[0], q[2]], "point_s": statistics.median(base)})
            print(f"{name:8s} {kind:20s} {rows[-1]['median_ratio']:.3f}x (quartiles {q[0]:.3f}-{q[2]:.3f}), "
                  f"point {rows[-1]['point_s']:.3f} s", flush=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(rows, f, indent=1)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
