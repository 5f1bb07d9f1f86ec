"""EULUMDAT (.ldt) reader: Ityp 0–3, Isym 0–4, several lamp sets, cd/klm to candela."""

import re

import numpy as np

from .errors import PhotometryError, warn
from .grid import check_angles, check_candela, consistent_poles, expand_type_c, scaled_candela
from .model import LuminousOpening, Photometry
from .tokens import MAX_VALUES, TokenStream, text_lines

_SYMMETRY = {0: "none", 1: "rotational", 2: "bilateral_0_180", 3: "bilateral_90_270", 4: "quadrant"}
_DECIMAL_COMMA = re.compile(r"(?<=\d),(?=\d)")


def _stored_planes(isym, mc):
    """Indices (into the Mc C-angles, wrapping) of the planes a file stores."""
    if isym == 1:
        return [0]
    if isym == 2:
        return list(range(mc // 2 + 1))
    if isym == 3:       # C270 through C0 to C90
        return [(3 * mc // 4 + i) % mc for i in range(mc // 2 + 1)]
    if isym == 4:
        return list(range(mc // 4 + 1))
    return list(range(mc))


def _mirror_images(c, isym):
    """The C angles each stored plane also stands for, by symmetry."""
    images = [c]
    if isym in (2, 4):
        images.append(360.0 - c)
    if isym in (3, 4):
        images.append(180.0 - c)
    if isym == 4:
        images.append(180.0 + c)
    return images


class _Lines:
    """The fixed-position header lines of a EULUMDAT file."""

    def __init__(self, lines, path):
        self.lines, self.path, self.pos = lines, path, 0

    def text(self):
        if self.pos >= len(self.lines):
            raise PhotometryError("unexpected end of file in the EULUMDAT header", self.path, len(self.lines))
        self.pos += 1
        return self.lines[self.pos - 1].strip()

    def number(self, what, integer=False, minimum=None, maximum=None):
        text = self.text()
        line = self.pos
        try:
            value = float(_DECIMAL_COMMA.sub(".", text).split()[0])
        except (ValueError, IndexError):
            raise PhotometryError(f"expected {what} (a number), found {text!r}", self.path, line) from None
        if not np.isfinite(value):
            raise PhotometryError(f"expected {what} (a finite number), found {text!r}", self.path, line)
        if integer:
            if value != int(value):
                raise PhotometryError(f"expected {what} (an integer), found {text!r}", self.path, line)
            value = int(value)
        if minimum is not None and value < minimum:
            raise PhotometryError(f"expected {what} >= {minimum}, found {value:g}", self.path, line)
        if maximum is not None and value > maximum:
            raise PhotometryError(f"expected {what} <= {maximum}, found {value:g}", self.path, line)
        return value


def _is_number(text):
    try:
        float(_DECIMAL_COMMA.sub(".", text.strip()))
        return True
    except ValueError:
        return False


def _lamp_sets(header, count, path):
    """Lamp sets, written field by field (the standard) or set by set (some tools)."""
    start = header.pos
    block = header.lines[start:start + 6 * count]
    if len(block) < 6 * count:
        raise PhotometryError(f"unexpected end of file in {count} lamp set(s)", path, len(header.lines))
    field_by_field = all(_is_number(t) for t in block[:count]) and \
        all(_is_number(t) for t in block[2 * count:3 * count])
    sets = []
    for i in range(count):
        rows = [block[f * count + i] for f in range(6)] if field_by_field else block[6 * i:6 * i + 6]
        line = start + 1 + (i if field_by_field else 6 * i)
        try:
            lamps = float(_DECIMAL_COMMA.sub(".", rows[0].strip()))
            flux = float(_DECIMAL_COMMA.sub(".", rows[2].strip()))
        except ValueError:
            raise PhotometryError(f"lamp set {i + 1}: expected number of lamps and total flux", path, line) from None
        if not (np.isfinite(lamps) and np.isfinite(flux)):
            raise PhotometryError(f"lamp set {i + 1}: non-finite number of lamps or flux", path, line)
        sets.append({"lamps": int(lamps), "type": rows[1].strip(), "flux_lm": flux,
                     "colour": rows[3].strip(), "cri": rows[4].strip(), "watts": rows[5].strip()})
    header.pos = start + 6 * count
    return sets


def read_ldt(path, data=None, tilt_deg=0.0):
    """Read a EULUMDAT file into a ``Photometry`` (intensities from the first lamp set)."""
    path = str(path)
    lines = text_lines(path, data, "a EULUMDAT")
    warnings = []
    h = _Lines(lines, path)
    company = h.text()
    ityp = h.number("Ityp (type indicator 0-3)", True, 0, 3)
    isym = h.number("Isym (symmetry indicator 0-4)", True, 0, 4)
    mc = h.number("Mc (number of C-planes)", True, 1, 100_000)
    dc = h.number("Dc (C-plane spacing)")
    ng = h.number("Ng (number of gamma angles)", True, 2, 100_000)
    dg = h.number("Dg (gamma spacing)")
    meta = {"COMPANY": company, "ITYP": str(ityp)}
    for key in ("REPORT", "LUMINAIRE", "LUMCAT", "FILENAME", "DATE_USER"):
        meta[key] = h.text()
    dims = [h.number(what) for what in (
        "luminaire length/diameter (mm)", "luminaire width (mm)", "luminaire height (mm)",
        "luminous area length/diameter (mm)", "luminous area width (mm)",
        "luminous area height C0 (mm)", "luminous area height C90 (mm)",
        "luminous area height C180 (mm)", "luminous area height C270 (mm)")]
    dff = h.number("downward flux fraction (%)")
    lorl = h.number("light output ratio of the luminaire (%)")
    conversion = h.number("conversion factor for luminous intensities")
    tilt_measured = h.number("tilt of the luminaire during measurement")
    n_sets = h.number("number of lamp sets", True, 1, 1000)
    sets = _lamp_sets(h, n_sets, path)
    if isym in (2, 3) and mc % 2 or isym == 4 and mc % 4:
        raise PhotometryError(f"Mc = {mc} does not fit symmetry Isym = {isym}", path, 4)

    stored = _stored_planes(isym, mc)
    numeric = [_DECIMAL_COMMA.sub(".", t) for t in lines[h.pos:]]
    tokens = TokenStream(numeric, h.pos + 1, path)
    if len(stored) * ng > MAX_VALUES:
        raise PhotometryError(f"{len(stored)} x {ng} intensities is more than any real file holds", path, 4)
    ratios = tokens.numbers(10, "direct ratio")
    angle_line = tokens.line()
    c_all = tokens.numbers(mc, "C angle")
    gamma_line = tokens.line()
    gamma = tokens.numbers(ng, "gamma angle")
    values_line = tokens.line()
    values = tokens.numbers(len(stored) * ng, "luminous intensity (cd/klm)").reshape(len(stored), ng)
    rest = tokens.rest()
    if rest:
        warn(warnings, f"{len(rest)} value(s) after the declared intensities ignored, from line {rest[0][1]}", path)

    check_angles(c_all, "C angle", 0.0, 360.0, path, angle_line)
    check_angles(gamma, "gamma angle", 0.0, 180.0, path, gamma_line)
    if dc > 0 and mc > 1 and not np.allclose(np.diff(c_all), dc, atol=1e-3):
        warn(warnings, f"Dc = {dc:g} disagrees with the listed C angles (steps {np.diff(c_all).min():g}..{np.diff(c_all).max():g}); the listed angles are used", path)
    if dg > 0 and not np.allclose(np.diff(gamma), dg, atol=1e-3):
        warn(warnings, f"Dg = {dg:g} disagrees with the listed gamma angles; the listed angles are used", path)

    first = sets[0]
    absolute = first["lamps"] < 0
    candela = check_candela(scaled_candela(values, conversion * first["flux_lm"] / 1000.0), path, warnings, values_line)
    if isym == 1 or (isym == 0 and mc == 1):
        c_full, v_full = np.array([0.0]), candela[:1]
    else:
        c_st = c_all[stored]
        c_full = np.concatenate([np.mod(img, 360.0) for img in _mirror_images(c_st, isym)])
        v_full = np.concatenate([candela] * (len(c_full) // len(c_st)))
        order = np.argsort(c_full, kind="stable")
        c_full, v_full = c_full[order], v_full[order]
        keep = np.concatenate([[True], np.diff(c_full) > 1e-6])
        c_full, v_full = c_full[keep], v_full[keep]
    _, phi, theta, grid = expand_type_c(c_full, gamma, v_full, path, warnings, angle_line)
    grid = consistent_poles(theta, grid, path, warnings)

    model = Photometry(
        path=path, format="ldt", version="EULUMDAT", photometric_type="C", symmetry=_SYMMETRY[isym],
        theta_deg=theta, phi_deg=phi, candela=grid, full_azimuth=True,
        horizontal_deg=c_all[stored] if isym not in (1,) else c_all[:1], vertical_deg=gamma,
        multiplier=float(conversion), lumens_rated=None if absolute else float(first["flux_lm"]),
        n_lamps=abs(first["lamps"]), tilt=None,
        luminous_opening=_opening(dims[3], dims[4], dims[5:9]),
        keywords=dict(meta, DFF=str(dff), LORL=str(lorl), TILT_MEASURED=str(tilt_measured),
                      LAMP_SETS=sets, LAMP_SET_USED="1", DIRECT_RATIOS=[float(r) for r in ratios]),
        warnings=tuple(warnings))
    if first["flux_lm"] > 0 and lorl > 0:
        ratio = 100.0 * model.flux() / first["flux_lm"]
        if abs(ratio - lorl) > max(5.0, 0.05 * lorl):
            warn(warnings, f"integrated flux is {ratio:.1f}% of the lamp flux but LORL says {lorl:g}%", path)
            object.__setattr__(model, "warnings", tuple(warnings))
    return model


def _opening(length_mm, width_mm, heights_mm):
    """EULUMDAT luminous area: length lies along C0-C180 (LM-63 'width'), width along C90-C270."""
    length, width, height = length_mm / 1000.0, width_mm / 1000.0, max(heights_mm) / 1000.0
    if length <= 0 and width <= 0:
        return LuminousOpening("point", 0.0, 0.0, 0.0)
    if width <= 0:
        shape = "vertical_cylinder" if height > 0 else "circular"
        return LuminousOpening(shape, length, length, height)
    shape = "rectangular_with_luminous_sides" if height > 0 else "rectangular"
    return LuminousOpening(shape, length, width, height)
