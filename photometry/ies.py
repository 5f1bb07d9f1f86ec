"""IES LM-63 reader: 1986 (no header), IESNA91, LM-63-1995, LM-63-2002, LM-63-2019."""

import os
import re

import numpy as np

from .errors import PhotometryError, warn
from .grid import check_candela, consistent_poles, expand_type_ab, expand_type_c, scaled_candela
from .model import LuminousOpening, Photometry
from .tokens import MAX_VALUES, TokenStream, decode, split_lines, text_lines

FEET = 0.3048
_TYPES = {1: "C", 2: "B", 3: "A"}
_KEYWORD = re.compile(r"^\s*\[([^\]]*)\]\s*(.*?)\s*$")

# LM-63-2019: file generation type stored where older versions kept the
# "ballast-lamp photometric factor". It never scales intensity.
FILE_GENERATION = {
    1.00001: "undefined",
    1.00010: "computer simulation",
    1.00000: "test at an unaccredited laboratory",
    1.00100: "test at an unaccredited laboratory, lumen scaled",
    1.01000: "test at an unaccredited laboratory, interpolated angles",
    1.01100: "test at an unaccredited laboratory, interpolated angles, lumen scaled",
    1.10000: "test at an accredited laboratory",
    1.10100: "test at an accredited laboratory, lumen scaled",
    1.11000: "test at an accredited laboratory, interpolated angles",
    1.11100: "test at an accredited laboratory, interpolated angles, lumen scaled",
}


def _version(first_line):
    head = first_line.strip().upper().replace(" ", "")
    if head.startswith("IES:LM-63-2019"):
        return "LM-63-2019"
    if head.startswith("IESNA:LM-63-2002"):
        return "LM-63-2002"
    if head.startswith("IESNA:LM-63-1995"):
        return "LM-63-1995"
    if head.startswith("IESNA91"):
        return "IESNA91"
    if head.startswith("IESNA") or head.startswith("IES:"):
        return first_line.strip()
    return "LM-63-1986"


def luminous_opening(width, length, height, to_metres):
    """Shape from the signs of width/length/height (LM-63-2019 Table 1)."""
    w, l, h = (abs(x) * to_metres for x in (width, length, height))
    sw, sl, sh = (0 if x == 0 else (1 if x > 0 else -1) for x in (width, length, height))
    table = {
        (0, 0, 0): "point",
        (1, 1, 0): "rectangular",
        (1, 1, 1): "rectangular_with_luminous_sides",
        (-1, -1, 0): "circular" if abs(width - length) < 1e-9 else "elliptical",
        (-1, -1, 1): "vertical_cylinder" if abs(width - length) < 1e-9 else "vertical_elliptical_cylinder",
        (-1, -1, -1): "spherical" if abs(width - length) < 1e-9 and abs(width - height) < 1e-9 else "ellipsoidal",
        (-1, 1, -1): "horizontal_cylinder_along_length",
        (1, -1, -1): "horizontal_cylinder_along_width",
    }
    return LuminousOpening(table.get((sw, sl, sh), "unknown"), w, l, h)


def _read_tilt(tokens, path, source):
    geometry = tokens.integer("TILT lamp-to-luminaire geometry (1, 2 or 3)", 1, 3)
    count = tokens.integer("number of TILT angle/factor pairs", 1, 10_000)
    line = tokens.line()
    angles = tokens.numbers(count, "TILT angle")
    factors = tokens.numbers(count, "TILT multiplying factor")
    if np.any(np.diff(angles) <= 0):
        raise PhotometryError("TILT angles must be strictly ascending", path, line)
    if np.any(factors < 0):
        raise PhotometryError("TILT multiplying factors must not be negative", path, line)
    return {"source": source, "lamp_to_luminaire_geometry": geometry,
            "angles_deg": [float(a) for a in angles], "factors": [float(f) for f in factors]}


def _tilt_factor(tilt, tilt_deg, warnings, path):
    angles, factors = np.array(tilt["angles_deg"]), np.array(tilt["factors"])
    if tilt_deg < angles[0] - 1e-9 or tilt_deg > angles[-1] + 1e-9:
        warn(warnings, f"lamp tilt {tilt_deg:g}° outside the TILT table {angles[0]:g}..{angles[-1]:g}°; nearest factor used", path)
    return float(np.interp(tilt_deg, angles, factors))


def read_ies(path, data=None, tilt_deg=0.0):
    """Read an IES LM-63 file into a ``Photometry``."""
    path = str(path)
    lines = text_lines(path, data, "an IES LM-63")
    warnings = []
    version = _version(lines[0])
    start = 0 if version == "LM-63-1986" else 1

    keywords, last_key, tilt_line = {}, None, None
    for i in range(start, len(lines)):
        text = lines[i].strip()
        if text.upper().replace(" ", "").startswith("TILT="):
            tilt_line = i
            break
        m = _KEYWORD.match(text)
        if m:
            key, value = m.group(1).strip().upper(), m.group(2)
            if key == "MORE" and last_key is not None:
                keywords[last_key] = (keywords[last_key] + "\n" + value).strip()
            else:
                keywords[key] = (keywords[key] + "\n" + value) if key in keywords else value
                last_key = key
        elif text and version == "LM-63-1986":
            keywords.setdefault("HEADER", "")
            keywords["HEADER"] = (keywords["HEADER"] + "\n" + text).strip()
    if tilt_line is None:
        raise PhotometryError("no TILT= line: expected TILT=NONE, TILT=INCLUDE or TILT=<file>", path, len(lines))

    tilt_spec = lines[tilt_line].strip().split("=", 1)[1].strip()
    tokens = TokenStream(lines[tilt_line + 1:], tilt_line + 2, path)
    tilt = None
    if tilt_spec.upper() == "INCLUDE":
        tilt = _read_tilt(tokens, path, "INCLUDE")
    elif tilt_spec.upper() != "NONE":
        tilt_path = os.path.join(os.path.dirname(os.path.abspath(path)), tilt_spec)
        if not os.path.isfile(tilt_path):
            raise PhotometryError(f"TILT file {tilt_spec!r} not found next to the IES file ({tilt_path})", path, tilt_line + 1)
        with open(tilt_path, "rb") as f:
            tilt_lines = split_lines(decode(f.read()))
        tilt = _read_tilt(TokenStream(tilt_lines, 1, tilt_path), tilt_path, tilt_spec)

    n_lamps = tokens.integer("number of lamps")
    lumens = tokens.number("lumens per lamp")
    multiplier = tokens.number("candela multiplier")
    header_line = tokens.line()
    n_v = tokens.integer("number of vertical angles", 1, MAX_VALUES)
    n_h = tokens.integer("number of horizontal angles", 1, MAX_VALUES)
    if n_v * n_h > MAX_VALUES:
        raise PhotometryError(f"{n_v} x {n_h} candela values is more than any real file holds ({MAX_VALUES})", path, header_line)
    ptype = tokens.integer("photometric type (1 = C, 2 = B, 3 = A)")
    if ptype not in _TYPES:
        raise PhotometryError(f"unknown photometric type {ptype} (expected 1 = C, 2 = B or 3 = A)", path, header_line)
    units = tokens.integer("units type (1 = feet, 2 = metres)")
    if units not in (1, 2):
        raise PhotometryError(f"unknown units type {units} (expected 1 = feet or 2 = metres)", path, header_line)
    width = tokens.number("luminous opening width")
    length = tokens.number("luminous opening length")
    height = tokens.number("luminous opening height")
    ballast = tokens.number("ballast factor")
    third = tokens.number("ballast-lamp photometric factor / file generation type")
    watts = tokens.number("input watts")

    factor = multiplier * ballast
    if version == "LM-63-2019":
        generation = FILE_GENERATION.get(round(third, 5))
        keywords["_FILE_GENERATION_TYPE"] = generation or f"unknown ({third:g})"
        if generation is None:
            warn(warnings, f"unknown LM-63-2019 file generation type {third:g}", path)
    elif version in ("LM-63-1986", "IESNA91", "LM-63-1995"):
        factor *= third        # a real intensity factor before LM-63-2002
    elif third != 1.0:
        warn(warnings, f"'future use' field is {third:g}, expected 1; ignored", path)

    angle_line = tokens.line()
    vertical = tokens.numbers(n_v, "vertical angle")
    horizontal = tokens.numbers(n_h, "horizontal angle")
    values_line = tokens.line()
    values = tokens.numbers(n_v * n_h, "candela value").reshape(n_h, n_v)
    rest = tokens.rest()
    if rest:
        shown = " ".join(t for t, _ in rest[:3]) + (" ..." if len(rest) > 3 else "")
        warn(warnings, f"{len(rest)} token(s) after the declared data ignored, from line {rest[0][1]}: {shown}", path)

    if tilt is not None:
        tilt = dict(tilt, lamp_tilt_deg=float(tilt_deg))
        tilt["factor"] = _tilt_factor(tilt, tilt_deg, warnings, path)
        factor *= tilt["factor"]
    if factor < 0:
        raise PhotometryError(f"negative candela multiplier {factor:g}", path, header_line)
    candela = check_candela(scaled_candela(values, factor), path, warnings, values_line)
    kind = _TYPES[ptype]
    if kind == "C":
        symmetry, phi, theta, grid = expand_type_c(horizontal, vertical, candela, path, warnings, angle_line)
    else:
        symmetry, phi, theta, grid = expand_type_ab(horizontal, vertical, candela, path, warnings, angle_line)
    grid = consistent_poles(theta, grid, path, warnings, kind)
    return Photometry(
        path=path, format="ies", version=version, photometric_type=kind, symmetry=symmetry,
        theta_deg=theta, phi_deg=phi, candela=grid, full_azimuth=(kind == "C"),
        horizontal_deg=horizontal, vertical_deg=vertical, multiplier=float(multiplier),
        lumens_rated=None if lumens < 0 else float(lumens * n_lamps), n_lamps=n_lamps,
        tilt=tilt, luminous_opening=luminous_opening(width, length, height, FEET if units == 1 else 1.0),
        keywords=dict(keywords, _BALLAST_FACTOR=str(ballast), _INPUT_WATTS=str(watts)),
        warnings=tuple(warnings))


def format_ies(vertical_deg, horizontal_deg, candela, keywords=None, lumens_per_lamp=-1.0,
               n_lamps=1, multiplier=1.0, opening_m=(0.0, 0.0, 0.0), watts=0.0, per_line=10,
               photometric_type="C"):
    """LM-63-2002 text for a candela grid ``candela[n_horizontal, n_vertical]`` (Type C by
    default; "B" or "A" for those types, angles H and V as the file lists them)."""
    candela = np.asarray(candela, dtype=np.float64)
    keywords = dict(keywords or {})
    keywords.setdefault("TEST", "generated")
    keywords.setdefault("MANUFAC", "mitsuba-photometric")
    out = ["IESNA:LM-63-2002"] + [f"[{k}] {v}" for k, v in keywords.items()] + ["TILT=NONE"]
    w, l, h = opening_m
    code = {"C": 1, "B": 2, "A": 3}[photometric_type]
    out.append(f"{n_lamps} {lumens_per_lamp:g} {multiplier:g} {len(vertical_deg)} {len(horizontal_deg)} {code} 2 "
               f"{w:g} {l:g} {h:g}")
    out.append(f"1.0 1.0 {watts:g}")

    def rows(values):
        values = [f"{v:.6g}" for v in values]
        return [" ".join(values[i:i + per_line]) for i in range(0, len(values), per_line)]
    out += rows(vertical_deg) + rows(horizontal_deg)
    for plane in candela:
        out += rows(plane)
    return "\n".join(out) + "\n"
