"""The photometric model shared by every file format.

Directions live in the luminaire frame of Mitsuba's lights: nadir (γ = 0) is
local +Z, C = 0° is local +X and C grows counterclockwise seen from above the
luminaire (LM-63), which puts C = 90° at local −Y:

    d(C, γ) = (sin γ cos C, −sin γ sin C, cos γ)

Every photometric type is stored on one canonical spherical grid (θ, φ) with
its own polar axis, u(θ, φ) = (sin θ cos φ, sin θ sin φ, cos θ) and
d = FRAME[type] @ u:

* Type C: θ = γ, φ = C (polar axis = nadir).
* Type B: θ = 90° − H, φ = V; d(H, V) = (cos H sin V, −sin H, cos H cos V).
  The polar axis is the luminaire's lateral axis (−Y), V turns the B-plane
  about it (V > 0 towards C = 0°) and H is the lateral angle inside the plane
  (H > 0 towards C = 90°). (H, V) = (0, 0) is the beam axis, local +Z.
* Type A: θ = 90° − H, φ = V; d(H, V) = (sin H, −cos H sin V, cos H cos V),
  i.e. Type B turned 90° about the beam axis (polar axis +X).
"""

from dataclasses import dataclass, field

import math

import numpy as np

FRAME = {
    "C": np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]),
    "B": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]),
    "A": np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]),
}


@dataclass(frozen=True)
class LuminousOpening:
    """The luminous opening of LM-63-2019 Table 1, dimensions in metres."""

    shape: str
    width_m: float
    length_m: float
    height_m: float

    def as_dict(self):
        return {"shape": self.shape, "width_m": self.width_m,
                "length_m": self.length_m, "height_m": self.height_m}


def _readonly(a):
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def zone_bounds(angles, lo=None, hi=None):
    """Zone boundaries: midpoints between measured angles, clipped to the measured range."""
    mid = 0.5 * (angles[1:] + angles[:-1])
    first = angles[0] if lo is None else lo
    last = angles[-1] if hi is None else hi
    return np.concatenate([[first], mid, [last]])


@dataclass(frozen=True, eq=False)
class Photometry:
    """An immutable photometric model: the candela grid on the full range it covers.

    ``theta_deg`` (ascending) and ``phi_deg`` (ascending) are the canonical grid
    axes, ``candela[k, j]`` the intensity at (phi_deg[k], theta_deg[j]) with every
    factor of the file applied (multiplier, ballast factor, tilt, lamp flux).
    ``full_azimuth`` says whether φ spans 0..360° (closed: the 360° plane is the 0° plane).
    """

    path: str
    format: str
    version: str
    photometric_type: str
    symmetry: str
    theta_deg: np.ndarray
    phi_deg: np.ndarray
    candela: np.ndarray
    full_azimuth: bool
    horizontal_deg: np.ndarray
    vertical_deg: np.ndarray
    multiplier: float = 1.0
    lumens_rated: float | None = None
    n_lamps: int = 1
    tilt: dict | None = None
    luminous_opening: LuminousOpening = LuminousOpening("point", 0.0, 0.0, 0.0)
    keywords: dict = field(default_factory=dict)
    warnings: tuple = ()

    def __post_init__(self):
        for name in ("theta_deg", "phi_deg", "candela", "horizontal_deg", "vertical_deg"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))
        assert self.candela.shape == (len(self.phi_deg), len(self.theta_deg))

    # -- frame ------------------------------------------------------------
    @property
    def frame(self):
        return FRAME[self.photometric_type]

    def canonical_to_local(self, theta_deg, phi_deg):
        """Unit vectors (..., 3) in the luminaire frame for canonical angles."""
        t, p = np.radians(theta_deg), np.radians(phi_deg)
        u = np.stack(np.broadcast_arrays(np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)), -1)
        return u @ self.frame.T

    def local_to_canonical(self, dirs):
        """Canonical (θ, φ) in degrees of unit vectors in the luminaire frame."""
        u = np.asarray(dirs, dtype=np.float64) @ self.frame
        theta = np.degrees(np.arctan2(np.hypot(u[..., 0], u[..., 1]), u[..., 2]))
        phi = np.degrees(np.arctan2(u[..., 1], u[..., 0]))
        if self.full_azimuth:
            phi = np.mod(phi, 360.0)
        return theta, phi

    def file_to_canonical(self, h_deg, v_deg):
        """The file's own (horizontal, vertical) angles to canonical (θ, φ)."""
        h, v = np.asarray(h_deg, dtype=np.float64), np.asarray(v_deg, dtype=np.float64)
        if self.photometric_type == "C":
            return v, np.mod(h, 360.0)
        return 90.0 - h, v

    # -- sampling ---------------------------------------------------------
    def sample_canonical(self, theta_deg, phi_deg):
        """Bilinear (θ, φ) interpolation of the grid; zero outside the measured range."""
        theta, phi = np.broadcast_arrays(np.asarray(theta_deg, float), np.asarray(phi_deg, float))
        th, ph, grid = self.theta_deg, self.phi_deg, self.candela
        inside = (theta >= th[0]) & (theta <= th[-1]) & (phi >= ph[0]) & (phi <= ph[-1])
        j = np.clip(np.searchsorted(th, theta, side="right") - 1, 0, len(th) - 2) if len(th) > 1 else np.zeros(theta.shape, int)
        k = np.clip(np.searchsorted(ph, phi, side="right") - 1, 0, len(ph) - 2) if len(ph) > 1 else np.zeros(phi.shape, int)
        if len(th) > 1:
            wt = np.clip((theta - th[j]) / (th[j + 1] - th[j]), 0.0, 1.0)
            j1 = j + 1
        else:
            wt, j1 = np.zeros(theta.shape), j
        if len(ph) > 1:
            wp = np.clip((phi - ph[k]) / (ph[k + 1] - ph[k]), 0.0, 1.0)
            k1 = k + 1
        else:
            wp, k1 = np.zeros(phi.shape), k
        lower = (1 - wt) * grid[k, j] + wt * grid[k, j1]
        upper = (1 - wt) * grid[k1, j] + wt * grid[k1, j1]
        return np.where(inside, (1 - wp) * lower + wp * upper, 0.0)

    def candela_at(self, h_deg, v_deg):
        """Bilinear candela in the file's own angles (Type C: C, γ; Types A/B: H, V)."""
        theta, phi = self.file_to_canonical(h_deg, v_deg)
        return self.sample_canonical(theta, phi)

    def evaluate(self, dirs):
        """Bilinear candela for (N, 3) unit vectors in the luminaire frame."""
        return self.sample_canonical(*self.local_to_canonical(dirs))

    # -- photometric quantities -------------------------------------------
    def zone_solid_angles(self):
        """Solid angle (sr) of each grid node's zone, shape of ``candela``."""
        tb = np.radians(zone_bounds(self.theta_deg))
        dcos = np.cos(tb[:-1]) - np.cos(tb[1:])
        if len(self.phi_deg) == 1:
            dphi = np.array([2 * np.pi])
        else:
            dphi = np.diff(np.radians(zone_bounds(self.phi_deg)))
        return dphi[:, None] * dcos[None, :]

    def flux(self, method="zonal"):
        """Luminous flux in lumens on the measured grid.

        ``"zonal"`` (default): the IES zonal-lumen sum, each node owning the zone
        between the midpoints to its neighbours (exact for non-uniform steps).
        ``"trapezoid"``: the trapezoid rule on I(θ, φ) sin θ; the two differ by
        several percent on coarse grids of peaked beams (quadrature error).
        """
        if method == "zonal":
            return float(np.sum(self.candela * self.zone_solid_angles()))
        if method == "trapezoid":
            t, p = np.radians(self.theta_deg), np.radians(self.phi_deg)
            inner = np.trapezoid(self.candela * np.sin(t)[None, :], t, axis=1)
            return float(np.trapezoid(inner, p) if len(p) > 1 else 2 * np.pi * inner[0])
        raise ValueError(f"unknown flux method {method!r} (expected 'zonal' or 'trapezoid')")

    def quadrature(self, theta_step_deg=0.5, phi_step_deg=1.0, order=3, rotational=False):
        """Nodes and solid angles (sr) over the measured range, in the luminaire frame:
        Gauss–Legendre in θ (weight sin θ) and in φ on every interval between measured
        rings and planes, split into pieces of at most ``theta_step_deg`` and ``phi_step_deg``. The bilinear model is
        linear in θ and in φ within a cell, so it is integrated exactly whatever the step; a
        smooth solid is integrated to the step's accuracy. (A rule in cos θ with uniform steps
        puts its first ring 3° from the pole and misses a narrow beam's flux by a percent.)
        ``rotational``: for a function of θ alone, one φ node (φ = 0, weight 2π)."""
        x, w = np.polynomial.legendre.leggauss(order)

        def nodes(breaks, max_step_deg):
            breaks = np.radians(np.unique(breaks))
            lo, hi = breaks[:-1], breaks[1:]
            pieces = np.maximum(np.ceil((hi - lo) / math.radians(max_step_deg) - 1e-9), 1).astype(int)
            width = np.repeat((hi - lo) / pieces, pieces)
            k = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)    # piece within its interval
            half = 0.5 * width
            t = (np.repeat(lo, pieces) + k * width + half)[:, None] + half[:, None] * x[None, :]
            return t.ravel(), (half[:, None] * w[None, :]).ravel()

        theta, w_theta = nodes(self.theta_deg, theta_step_deg)
        w_theta = w_theta * np.sin(theta)
        if rotational:
            breaks = None
        elif len(self.phi_deg) == 1 or self.full_azimuth:
            breaks = np.concatenate([np.mod(self.phi_deg, 360.0), [0.0, 360.0]]) if len(self.phi_deg) > 1 \
                else np.array([0.0, 360.0])
        else:
            breaks = self.phi_deg
        phi, w_phi = (np.zeros(1), np.full(1, 2 * np.pi)) if breaks is None else nodes(breaks, phi_step_deg)
        T, P = np.meshgrid(theta, phi, indexing="ij")
        u = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
        return u @ self.frame.T, (w_theta[:, None] * w_phi[None, :]).ravel()

    def flux_above_horizon(self):
        """Zonal flux (lm) emitted above the luminaire's horizontal plane (local z < 0,
        γ > 90° for Type C); nodes on the horizon count half."""
        th, ph = np.meshgrid(self.theta_deg, self.phi_deg)
        z = self.canonical_to_local(th, ph)[..., 2]
        share = np.where(z < -1e-9, 1.0, np.where(z <= 1e-9, 0.5, 0.0))
        return float(np.sum(self.candela * self.zone_solid_angles() * share))

    @property
    def max_candela(self):
        return float(self.candela.max()) if self.candela.size else 0.0

    def _spread_angle(self, fraction):
        """Full angle (deg) of the region above `fraction` of the peak, along the
        great circle through the peak and the polar axis (both sides of the peak)."""
        if self.max_candela <= 0:
            return 0.0
        k, j = np.unravel_index(np.argmax(self.candela), self.candela.shape)
        phi0 = self.phi_deg[k]
        # Walk the great circle θ ∈ [0, 360): θ > 180 continues on the opposite half-plane.
        s = np.arange(0.0, 360.0, 0.05)
        theta = np.where(s <= 180.0, s, 360.0 - s)
        phi = np.where(s <= 180.0, phi0, phi0 + 180.0)
        if self.full_azimuth:
            phi = np.mod(phi, 360.0)
        values = self.sample_canonical(theta, phi)
        start = self.theta_deg[j]
        i0 = int(round(start / 0.05))
        above = values >= fraction * self.max_candela
        n = len(s)
        fwd = 0
        while fwd < n and above[(i0 + fwd) % n]:
            fwd += 1
        back = 0
        while back < n and above[(i0 - back) % n]:
            back += 1
        return float(min(360.0, (fwd + back - 1) * 0.05)) if fwd else 0.0

    @property
    def beam_angle_deg(self):
        """Full angle within which the intensity stays above 50% of the peak."""
        return self._spread_angle(0.5)

    @property
    def field_angle_deg(self):
        """Full angle within which the intensity stays above 10% of the peak."""
        return self._spread_angle(0.1)

    # -- symmetry -----------------------------------------------------------
    def _mirror_holds(self, axis, tol):
        """I(u) = I(u with component ``axis`` negated) at every node, within tol (cd)."""
        th, ph = np.meshgrid(self.theta_deg, self.phi_deg)
        t, p = np.radians(th), np.radians(ph)
        u = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
        u[..., axis] = -u[..., axis]
        theta = np.degrees(np.arctan2(np.hypot(u[..., 0], u[..., 1]), u[..., 2]))
        phi = np.degrees(np.arctan2(u[..., 1], u[..., 0]))
        if self.full_azimuth:
            phi = np.mod(phi, 360.0)
            phi = np.where(phi > self.phi_deg[-1], phi - 360.0, phi)
        # Outside the measured range there is nothing to compare with: the range itself breaks it.
        inside = ((theta >= self.theta_deg[0] - 1e-9) & (theta <= self.theta_deg[-1] + 1e-9)
                  & (phi >= self.phi_deg[0] - 1e-9) & (phi <= self.phi_deg[-1] + 1e-9))
        if not np.all(inside | (self.candela == 0.0)):
            return False
        mirrored = self.sample_canonical(np.clip(theta, self.theta_deg[0], self.theta_deg[-1]),
                                         np.clip(phi, self.phi_deg[0], self.phi_deg[-1]))
        return bool(np.all(np.abs(mirrored - self.candela) <= tol))

    def detected_symmetry(self, rel_tol=5e-4):
        """The largest symmetry of the candela data itself (within ``rel_tol`` of the peak,
        the precision files are written with), whatever the listed angles declare: two
        identical planes at 0° and 360° are rotational content. Type C: rotational, quadrant,
        bilateral_0_180, bilateral_90_270 or none; Types A/B: lateral_vertical, lateral,
        vertical or none. It always includes the declared symmetry."""
        tol = rel_tol * max(self.max_candela, 1e-300)
        if self.photometric_type == "C" and self.full_azimuth and np.all(np.abs(self.candela - self.candela[:1]) <= tol):
            return "rotational"
        # The two mirror planes of each type (canonical axis each negates) and the name of both.
        mirrors, both = (({"bilateral_0_180": 1, "bilateral_90_270": 0}, "quadrant") if self.photometric_type == "C"
                         else ({"lateral": 2, "vertical": 1}, "lateral_vertical"))
        held = {name for name, axis in mirrors.items()
                if self.symmetry in (name, both) or self._mirror_holds(axis, tol)}
        if len(held) == 2:
            return both
        return held.pop() if held else "none"

    # -- reconstruction ---------------------------------------------------
    def reconstruct(self, **settings):
        """The smooth photometric solid of this grid (see ``photometry.reconstruction``)."""
        from .reconstruction import reconstruct
        return reconstruct(self, **settings)

    def _stated_lor(self):
        """The light output ratio the file itself states (EULUMDAT's LORL, as a fraction)."""
        try:
            value = float((getattr(self, "keywords", None) or {}).get("LORL", "nan")) / 100.0
        except ValueError:
            return None
        return value if value == value else None

    def info(self):
        """A JSON-ready summary (what ``photometric info --json`` prints)."""
        zonal = self.flux()
        return {
            "path": self.path,
            "format": self.format,
            "version": self.version,
            "photometric_type": self.photometric_type,
            "symmetry": self.symmetry,
            "symmetry_detected": self.detected_symmetry(),
            "n_vertical": int(len(self.vertical_deg)),
            "n_horizontal": int(len(self.horizontal_deg)),
            "multiplier": self.multiplier,
            "tilt": self.tilt,
            "lumens_rated": self.lumens_rated,
            "lumens_integrated": round(zonal, 4),
            # light output ratio: the luminaire's (zonal) lumens over its lamps' rated lumens
            "light_output_ratio": round(zonal / self.lumens_rated, 5) if self.lumens_rated else None,
            "light_output_ratio_stated": self._stated_lor(),
            "lumens_trapezoid": round(self.flux("trapezoid"), 4),
            "max_candela": round(self.max_candela, 4),
            "beam_angle_deg": round(self.beam_angle_deg, 2),
            "field_angle_deg": round(self.field_angle_deg, 2),
            "luminous_opening": self.luminous_opening.as_dict(),
            "warnings": list(self.warnings),
        }
