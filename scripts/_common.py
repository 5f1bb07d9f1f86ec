"""What the benchmark and figure scripts share: the variant set up with this project's plugins,
timed renders, the relative MSE, the generated many-luminaire scenes, and the side-by-side
comparison figures. (Imported as ``_common`` by the scripts beside it.)"""

import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import os
import re
import time
import xml.etree.ElementTree as ET

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.join(HERE, "..", "scenes")


def mitsuba(variant="llvm_ad_rgb"):
    """Mitsuba and Dr.Jit with ``variant`` set and this project's plugins registered."""
    import drjit as dr
    import mitsuba as mi
    mi.set_variant(variant)
    import emitters
    emitters.register()
    return mi, dr


def grid_scene(mi, n, res, spp):
    """The many-luminaire benchmarks' scene without its luminaires: a floor under a grid of
    side × side places 1 m apart (3 m up), seen from in front and above, ``path`` depth 3.
    Returns (the scene dict, side)."""
    T = mi.ScalarTransform4f
    side = max(1, int(round(n ** 0.5)))
    scene = {"type": "scene", "integrator": {"type": "path", "max_depth": 3},
             "sensor": {"type": "perspective", "fov": 60,
                        "to_world": T().look_at(origin=[side / 2, -side, side + 3], target=[side / 2, side / 2, 0],
                                                up=[0, 0, 1]),
                        "film": {"type": "hdrfilm", "width": res, "height": res},
                        "sampler": {"type": "independent", "sample_count": spp}},
             "floor": {"type": "rectangle", "to_world": T().translate([side / 2, side / 2, 0]).scale(side + 4),
                       "bsdf": {"type": "diffuse"}}}
    return scene, side


def write_json(path, data):
    """``data`` as indented JSON at ``path`` (its folder made)."""
    import json
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        json.dump(data, f, indent=2)


def write_scene(root, source, out):
    """A scene's XML tree written to ``out``, with a ``<path>`` to ``source``'s folder first so its
    relative file names still resolve; returns ``out``."""
    root.insert(0, ET.Element("path", value=os.path.dirname(os.path.abspath(source))))
    ET.ElementTree(root).write(out, encoding="unicode")
    return out


def relative_mse(y, y_ref):
    """Mean squared error over the reference's mean square (float64)."""
    y, y_ref = np.asarray(y, dtype=np.float64), np.asarray(y_ref, dtype=np.float64)
    return float(((y - y_ref) ** 2).mean()) / max(float((y_ref ** 2).mean()), 1e-30)



def timed(mi, dr, scene, spp, seed):
    """Render and wait for it (Dr.Jit's LLVM backend runs asynchronously): (image, seconds)."""
    start = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=seed)
    dr.eval(img)
    dr.sync_thread()
    return img, time.perf_counter() - start



def selection_options(name):
    """A benchmark's selection name as plugin parameters: "grid2" is the grid with 2 leading
    luminaires chosen by exact weight; "grid", "tree", "exact", "uniform" as they are."""
    match = re.fullmatch(r"grid(\d+)", name)
    return {"selection": "grid", "leading": int(match.group(1))} if match else {"selection": name}


def add_selection(element, name):
    """``selection_options`` as XML children of an emitter element."""
    for key, value in selection_options(name).items():
        ET.SubElement(element, "integer" if key == "leading" else "string", name=key, value=str(value))


def as_array(path, out, selection, cluster=16):
    """The scene with every top-level photometric_point moved into one photometric_array."""
    with open(path, encoding="utf-8") as f:
        text = re.sub(r"<!--(.*?)-->", "", f.read(), flags=re.S)
    root = ET.fromstring(text)
    array = ET.Element("emitter", type="photometric_array", id="lamps")
    add_selection(array, selection)
    ET.SubElement(array, "integer", name="cluster", value=str(cluster))
    for e in [e for e in root if e.tag == "emitter" and e.get("type") == "photometric_point"]:
        root.remove(e)
        array.append(e)
    root.append(array)
    return write_scene(root, path, out)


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



def render(mi, dr, path, spp):
    scene = mi.load_file(path)
    mi.render(scene, spp=1)                      # compile once, time the real render
    start = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=1)
    dr.eval(img)
    dr.sync_thread()
    seconds = time.perf_counter() - start
    from emitters.tools.falsecolor import emitter_mask
    return np.array(img), seconds, emitter_mask(mi, scene)


def side_by_side(panels, out, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from emitters.tools import falsecolor
    lum = [falsecolor.luminance(img) for _, img, _, _ in panels]
    lit = [v[~mask] for v, (*_, mask) in zip(lum, panels)]        # surfaces, not the lamps seen
    # One exposure for all: the 99.9th percentile of the brightest lit surfaces at 0.95
    # (directly seen luminaires and fireflies may clip, lit surfaces do not).
    k = 0.95 / max(max(float(np.percentile(v, 99.9)), 1e-30) for v in lit)
    hi = max(falsecolor.auto_range(v)[1] for v in lit)
    n = len(panels)
    # a narrow last column holds the colour bar, so every image panel has the same width
    fig, axes = plt.subplots(2, n + 1, figsize=(4.2 * n + 1.2, 8.4), squeeze=False,
                             gridspec_kw={"width_ratios": [1.0] * n + [0.05]})
    axes[0, n].axis("off")
    for i, (label, img, seconds, _) in enumerate(panels):
        srgb = np.clip(img[..., :3] * k, 0, 1)
        srgb = np.where(srgb <= 0.0031308, 12.92 * srgb, 1.055 * srgb ** (1 / 2.4) - 0.055)
        axes[0, i].imshow(srgb)
        axes[0, i].set_title(f"{label}\n{seconds:.2f} s", fontsize=10)
        axes[0, i].axis("off")
        im = falsecolor.draw(axes[1, i], lum[i], "luminance", (hi / 300.0, hi), log=True, colorbar=False)
        axes[1, i].set_title(f"{label.split(' (')[0]}: luminance\nfalse colour, log scale", fontsize=9)
    fig.colorbar(im, cax=axes[1, n], label=falsecolor.UNITS["luminance"])
    fig.suptitle(title, fontsize=11)
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=100, bbox_inches="tight")
    print(f"wrote {out}")


def compare(scenes, default_out, plugin, doc):
    """The command line of the comparison scripts: render (label, scene file) pairs and write
    them side by side."""
    ap = argparse.ArgumentParser(description=doc)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--out", default=default_out)
    args = ap.parse_args()
    import drjit as dr
    import mitsuba as mi
    mi.set_variant(args.variant)
    import emitters
    emitters.register()
    panels = []
    for i, (label, name) in enumerate(scenes):
        img, seconds, mask = render(mi, dr, os.path.join(SCENES, name), args.spp)
        print(f"[{i + 1}/{len(scenes)}] {name}: {seconds:.2f} s at {args.spp} spp", flush=True)
        panels.append((label, img, seconds, mask))
    side_by_side(panels, args.out, f"{plugin}, {args.spp} spp, {args.variant}")
