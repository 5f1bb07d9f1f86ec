"""Render the Lambertian and photometric area scenes (rectangle panel, disk downlight, each
with an occluder) and write a labelled side-by-side PNG with render times.

    python scripts/compare_area.py [--spp 64] [--out docs/compare_area.png]
"""


import photometry  # noqa: F401  (points Dr.Jit at a working LLVM before it starts)
import argparse
import os

from compare_point import SCENES, render, side_by_side

PANELS = (("Lambertian panel (same lumens)", "area_rect_lambert.xml"),
          ("Photometric panel (batwing.ies)", "area_rect_photometric.xml"),
          ("Lambertian disk (same lumens)", "area_disk_lambert.xml"),
          ("Photometric disk (spot.ies)", "area_disk_photometric.xml"))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--out", default="docs/compare_area.png")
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
    side_by_side(panels, args.out, f"photometric_area, {args.spp} spp, {args.variant}")


if __name__ == "__main__":
    main()
