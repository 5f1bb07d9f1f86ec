"""Render the Lambertian (isotropic) and photometric point scenes and write a labelled
side-by-side PNG with render times: the images at one exposure that keeps the brightest
lit surface of either below clipping, and under them false-colour luminance (cd/m²) on one
logarithmic scale with its colour bar.

    python scripts/compare_point.py [--spp 64] [--out out/compare_point.png]
"""


import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import os
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.join(HERE, "..", "scenes")


def render(mi, dr, path, spp):
    scene = mi.load_file(path)
    mi.render(scene, spp=1)                      # compile once, time the real render
    start = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=1)
    dr.eval(img)
    dr.sync_thread()
    seconds = time.perf_counter() - start
    from emitters.falsecolor import emitter_mask
    return np.array(img), seconds, emitter_mask(mi, scene)


def side_by_side(panels, out, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from emitters import falsecolor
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


def main():
    compare((("Lambertian (isotropic, same lumens)", "point_lambert.xml"),
             ("Photometric (wallwasher.ies)", "point_photometric.xml")),
            "out/compare_point.png", "photometric_point", __doc__)


if __name__ == "__main__":
    main()
