"""Expansion of a file's stored planes to the full range they describe."""

import numpy as np

from .errors import PhotometryError, warn

_EPS = 1e-6


def check_angles(angles, what, lo, hi, path, line):
    """Angles must be finite, strictly ascending and inside [lo, hi]."""
    a = np.asarray(angles, dtype=np.float64)
    if len(a) == 0:
        raise PhotometryError(f"expected at least one {what}", path, line)
    if a[0] < lo - _EPS or a[-1] > hi + _EPS:
        raise PhotometryError(f"{what}s must lie in [{lo:g}, {hi:g}] degrees, found {a[0]:g}..{a[-1]:g}", path, line)
    steps = np.diff(a)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        kind = "duplicate" if steps[i] == 0 else "unsorted"
        raise PhotometryError(f"{what}s must be strictly ascending: {kind} value {a[i + 1]:g} after {a[i]:g}", path, line)
    return a


MAX_CANDELA = 1e15      # searchlights reach ~1e9 cd; beyond this float32 renders overflow


def check_candela(candela, path, warnings, line=None):
    """Refuse non-finite or implausibly large intensities (after the file's factors); warn
    on negative (clamped to zero) or all-zero ones."""
    c = np.array(candela, dtype=np.float64)
    bad = ~np.isfinite(c) | (np.abs(c) > MAX_CANDELA)
    if np.any(bad):
        first = c.ravel()[np.argmax(bad.ravel())]
        raise PhotometryError(f"candela value {first:g} (after the file's factors) is not finite or beyond any "
                              f"real luminaire ({MAX_CANDELA:g} cd)", path, line)
    if np.any(c < 0):
        warn(warnings, f"{int(np.sum(c < 0))} negative candela value(s) clamped to 0", path)
        c = np.maximum(c, 0.0)
    if not np.any(c > 0):
        warn(warnings, "all candela values are zero: the luminaire emits no light", path)
    return c


def scaled_candela(values, factor):
    """The file's values times its factors; an overflow becomes inf, which check_candela refuses
    with the file and line (numpy's floating-point warning would only repeat it, unclearly)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return np.asarray(values, dtype=np.float64) * factor


def consistent_poles(theta_deg, grid, path, warnings, photometric_type="C"):
    """A pole is one direction: planes that disagree there get their mean, with a warning that
    names the pole in the file's own angles (γ for Type C, H = ±90° for Types A and B)."""
    grid = np.array(grid, dtype=np.float64)
    if grid.shape[0] < 2:
        return grid
    for j, name in ((0, "first"), (-1, "last")):
        if abs(theta_deg[j]) > 1e-9 and abs(theta_deg[j] - 180.0) > 1e-9:
            continue
        col = grid[:, j]
        if col.max() - col.min() > 1e-6 * max(col.max(), 1.0):
            pole = (f"vertical angle {theta_deg[j]:g}°" if photometric_type == "C"
                    else f"horizontal angle H = {90.0 - theta_deg[j]:g}°")
            warn(warnings, f"the planes disagree at the pole, {pole} ({col.min():g}..{col.max():g} cd, "
                 "one direction); their mean is used", path)
            grid[:, j] = col.mean()
    return grid


def _mirror(angles, values, pivot):
    """Append the mirror image about `pivot` (angles ascending, ending at pivot)."""
    back = (2 * pivot - angles[:-1])[::-1]
    return np.concatenate([angles, back]), np.concatenate([values, values[:-1][::-1]], axis=0)


def expand_type_c(c_deg, gamma_deg, candela, path, warnings, line=None):
    """Type C planes to the closed range C = 0..360.

    Returns (symmetry, phi_deg, theta_deg, grid[n_phi, n_theta]).
    """
    c = check_angles(c_deg, "horizontal angle", 0.0, 360.0, path, line)
    g = check_angles(gamma_deg, "vertical angle", 0.0, 180.0, path, line)
    if len(g) < 2:
        raise PhotometryError("expected at least 2 vertical angles to define a distribution", path, line)
    grid = np.asarray(candela, dtype=np.float64)
    first, last = c[0], c[-1]
    if len(c) == 1:
        if abs(first) > _EPS:
            warn(warnings, f"single horizontal angle {first:g} (expected 0); treated as rotational symmetry", path)
        return "rotational", np.array([0.0, 360.0]), g, np.stack([grid[0], grid[0]])
    if abs(first) < _EPS and abs(last - 90.0) < _EPS:
        c2, v2 = _mirror(c, grid, 90.0)
        c4, v4 = _mirror(c2, v2, 180.0)
        return "quadrant", c4, g, v4
    if abs(first) < _EPS and abs(last - 180.0) < _EPS:
        c2, v2 = _mirror(c, grid, 180.0)
        return "bilateral_0_180", c2, g, v2
    if abs(first - 90.0) < _EPS and abs(last - 270.0) < _EPS:
        # Symmetric about the C90-C270 plane: I(C) = I(180° − C).
        full_c = np.mod(np.concatenate([c, 180.0 - c]), 360.0)
        full_v = np.concatenate([grid, grid])
        order = np.argsort(full_c, kind="stable")
        full_c, full_v = full_c[order], full_v[order]
        keep = np.concatenate([[True], np.diff(full_c) > _EPS])
        full_c, full_v = full_c[keep], full_v[keep]
        return "bilateral_90_270", np.append(full_c, 360.0), g, np.concatenate([full_v, full_v[:1]])
    if abs(first) < _EPS and last > 180.0 + _EPS:
        if abs(last - 360.0) < _EPS:
            if not np.allclose(grid[-1], grid[0], rtol=1e-3, atol=1e-6 * max(grid.max(), 1.0)):
                warn(warnings, "the C = 360° plane differs from the C = 0° plane (the same directions); "
                     "both set to their mean", path)
                grid = grid.copy()
                grid[0] = grid[-1] = 0.5 * (grid[0] + grid[-1])
            return "none", c, g, grid
        return "none", np.append(c, 360.0), g, np.concatenate([grid, grid[:1]])
    raise PhotometryError(
        f"unsupported horizontal angle range {first:g}..{last:g} for photometric type C "
        "(expected 0, 0..90, 0..180, 90..270 or 0..360)", path, line)


def expand_type_ab(h_deg, v_deg, candela, path, warnings, line=None):
    """Type A/B planes to H = −90..90, V as measured (mirrored when it starts at 0).

    Returns (symmetry, phi_deg = V, theta_deg = 90 − H ascending, grid[n_phi, n_theta]).
    """
    h = check_angles(h_deg, "horizontal angle", -90.0, 90.0, path, line)
    v = check_angles(v_deg, "vertical angle", -90.0, 90.0, path, line)
    grid = np.asarray(candela, dtype=np.float64)          # [n_h, n_v]
    if len(h) < 2 or len(v) < 2:
        raise PhotometryError("expected at least 2 horizontal and 2 vertical angles for photometric type A/B", path, line)
    symmetry = "none"
    if abs(h[0]) < _EPS:
        h = np.concatenate([-h[1:][::-1], h])
        grid = np.concatenate([grid[1:][::-1], grid], axis=0)
        symmetry = "lateral"
    elif h[0] > -90.0 + _EPS and h[0] > 0:
        raise PhotometryError(f"type A/B horizontal angles must start at 0 or -90, found {h[0]:g}", path, line)
    if abs(v[0]) < _EPS:
        v = np.concatenate([-v[1:][::-1], v])
        grid = np.concatenate([grid[:, 1:][:, ::-1], grid], axis=1)
        symmetry = "lateral_vertical" if symmetry == "lateral" else "vertical"
    theta = 90.0 - h[::-1]
    return symmetry, v, theta, grid[::-1].T
