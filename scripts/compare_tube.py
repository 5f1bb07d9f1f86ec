"""Render the Lambertian and photometric tube scenes (a tube luminaire over a table) and write
a labelled side-by-side PNG with render times.

    python scripts/compare_tube.py [--spp 64] [--out docs/compare_tube.png]
"""


import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import os

from compare_point import SCENES, render, side_by_side

PANELS = (("Lambertian tube (same lumens)", "tube_lambert.xml"),
          ("Photometric tube (batwing.ies, C0 along the tube)", "tube_photometric.xml"))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--out", default="docs/compare_tube.png")
    args = ap.parse_args()
    import drjit as dr
    import mitsuba as mi
    mi.set_variant(args.variant)
    import emitters
    emitters.register()
    panels = []
    for i, (label, name) in enumerate(PANELS):
        img, seconds = render(mi, dr, os.path.join(SCENES, name), args.spp)
        print(f"[{i + 1}/{len(PANELS)}] {name}: {seconds:.2f} s at {args.spp} spp", flush=True)
        panels.append((label, img, seconds))
    side_by_side(panels, args.out, f"photometric_cylinder, {args.spp} spp, {args.variant}")


if __name__ == "__main__":
    main()
