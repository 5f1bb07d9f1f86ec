"""The ``photometric`` command: info, render, and the tools built on them."""

import argparse
import json
import sys
import warnings


def _info(args):
    import photometry
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", photometry.PhotometryWarning)
        model = photometry.load(args.file, tilt_deg=args.tilt_deg)
    info = model.info()
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    opening = info["luminous_opening"]
    rated = "absolute photometry" if info["lumens_rated"] is None else f"{info['lumens_rated']:g} lm rated"
    print(f"{info['path']}\n  {info['format'].upper()} {info['version']}, type {info['photometric_type']}, "
          f"symmetry {info['symmetry']}, {info['n_vertical']} vertical x {info['n_horizontal']} horizontal angles")
    print(f"  flux {info['lumens_integrated']:.1f} lm (zonal), {rated}, multiplier {info['multiplier']:g}")
    print(f"  peak {info['max_candela']:.1f} cd, beam {info['beam_angle_deg']:.1f} deg, field {info['field_angle_deg']:.1f} deg")
    print(f"  luminous opening {opening['shape']} {opening['width_m']:g} x {opening['length_m']:g} x {opening['height_m']:g} m")
    if info["tilt"]:
        print(f"  TILT {info['tilt']['source']}: factor {info['tilt']['factor']:g} at {info['tilt']['lamp_tilt_deg']:g} deg")
    for w in info["warnings"]:
        print(f"  warning: {w}")
    return 0


def build_parser():
    parser = argparse.ArgumentParser(prog="photometric", description="Photometric luminaires for Mitsuba 3.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("info", help="summarise an IES or EULUMDAT file")
    p.add_argument("file")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--tilt-deg", type=float, default=0.0, help="lamp tilt for TILT tables (degrees)")
    p.set_defaults(run=_info)
    for extra in _EXTRA:
        extra(sub)
    return parser


_EXTRA = []


def main(argv=None):
    import photometry
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (photometry.PhotometryError, OSError) as e:
        print(f"photometric: error: {e}", file=sys.stderr)
        return 2
    except photometry.llvm.LLVMError as e:
        print(f"photometric: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
