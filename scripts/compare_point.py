"""Render the Lambertian (isotropic) and photometric point scenes and write a labelled
side-by-side PNG with render times (same exposure for both).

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
    return np.array(img), time.perf_counter() - start


def side_by_side(panels, out, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from emitters.cli import exposure_scale
    k = exposure_scale(panels[0][1])
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4.6))
    for ax, (label, img, seconds) in zip(np.atleast_1d(axes), panels):
        srgb = np.clip(img[..., :3] * k, 0, 1)
        srgb = np.where(srgb <= 0.0031308, 12.92 * srgb, 1.055 * srgb ** (1 / 2.4) - 0.055)
        ax.imshow(srgb)
        ax.set_title(f"{label}\n{seconds:.2f} s", fontsize=10)
        ax.axis("off")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=100)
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
        img, seconds = render(mi, dr, os.path.join(SCENES, name), args.spp)
        print(f"[{i + 1}/{len(scenes)}] {name}: {seconds:.2f} s at {args.spp} spp", flush=True)
        panels.append((label, img, seconds))
    side_by_side(panels, args.out, f"{plugin}, {args.spp} spp, {args.variant}")


def main():
    compare((("Lambertian (isotropic, same lumens)", "point_lambert.xml"),
             ("Photometric (wallwasher.ies)", "point_photometric.xml")),
            "out/compare_point.png", "photometric_point", __doc__)


if __name__ == "__main__":
    main()
