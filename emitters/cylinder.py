"""``photometric_cylinder``: a tube luminaire (fluorescent or LED tube), Lambertian or photometric.

Nest it in a Mitsuba ``cylinder`` shape (radius R, axis p0 → p1 of length ℓ); the tube's
outer surface emits, and with ``caps`` its two ends emit as disks.

Parameters
----------
filename : string, optional
    IES LM-63 or EULUMDAT file. Without it the tube is Lambertian with ``radiance``.
radiance : float | rgb | spectrum, default 1
    Lambertian radiance in cd/m² (used when there is no file).
intensity, raw_intensity, scale, tilt_deg, levels, tolerance, mode, method, resolution
    As for ``photometric_point`` (``mode_solid``, the old name of ``mode`` here, is deprecated).
caps : bool, default false
    The ends emit as disks of the same radiance. Mitsuba's cylinder is an open tube: the
    caps are not geometry, so they light the scene but are not seen, and their light
    samples are marked delta (no MIS: no BSDF ray can find them).
sampling : string, default "exact"
    ``"exact"``: the part of the true cylinder visible from the receiver is sampled through
    a solid-angle bintree over (β, axial position), β the angle the band subtends at the
    receiver, with an exact pdf (unbiased with MIS; passes Mitsuba's χ² test). This was
    ``mode``, a name now deprecated for it (``mode`` is the reconstruction's, as elsewhere).
    ``"planar"``: the published approximation, a 2R × ℓ rectangle through the axis facing the
    receiver (the light samples end on the tube surface so shadow rays are not blocked by it).
threshold_sr, subdivision_depth, point_ratio, grazing_cos
    As for ``photometric_area``; sizes are those of the tube (far field beyond
    ``point_ratio`` × max(2R, ℓ)).

Frame: the luminaire's C = 0° direction (local +X) is the tube axis p0 → p1 (LM-63: the 0°
plane is parallel to the lamps), its nadir (γ = 0, local +Z) is the cylinder's local +X, and
C = 90° (local −Y) is the cylinder's local +Y. Aim the nadir by rotating the cylinder about
its axis (docs/cylinder_frame.png).

Photometric radiance is uniform over the tube: L(ω) = I(ω) / A(ω) with the projected area
A(ω) = 2Rℓ sin ψ (+ πR² |cos ψ| with caps), ψ the angle between ω and the axis; without caps
A is floored at 2Rℓ·grazing_cos along the axis, so nothing diverges.
"""

import math
import warnings

import numpy as np



PLUGIN = "photometric_cylinder"
PARAMETERS = ("filename", "radiance", "intensity", "raw_intensity", "scale", "tilt_deg", "levels", "tolerance", "mode",
              "method", "resolution", "caps", "sampling", "threshold_sr", "subdivision_depth", "point_ratio",
              "grazing_cos")          # what the docstring lists (the CLI suggests from these)


def define(mi, dr):
    from .common import (checked_emission, checked_scale, checked_at_first_use, choice, color_norm, direction_sample, from_frame, load_emission,
                         offset_origin, opaque_rows, plugin_error, put_emission, recheck_after_edit,
                         reconstruction_settings, reload_file, renamed, shares_luminaire, spectral_tools,
                         subdivision_settings, to_frame)
    from .subdivision import PlanarSource, descend_bintree, normalised_fit, opaque_geometry

    shifted = spectral_tools(mi, dr)
    TWO_PI = 2.0 * math.pi

    class Tube:
        """World geometry of the tube and its per-receiver bintree over (s, t) ∈ [0, 1]²."""

        def __init__(self, c0, A, e1, e2, settings, planar):
            self.c0, self.A = c0, A
            self.length = float(np.linalg.norm(A))
            self.R = float(np.linalg.norm(e1))
            self.a = A / self.length
            self.e1 = e1 / self.R
            self.e2 = np.cross(self.a, self.e1)
            self.planar = planar
            # How s ∈ [0, 1] crosses the visible band: "beta", uniform in the angle the band
            # subtends at the receiver (sampling: the solid-angle density stays bounded at the
            # silhouettes), or "phi", uniform in arc (photometric_direct's chord leaves).
            self.param = "beta"
            self.threshold = settings["threshold_sr"]
            self.max_depth = settings["max_depth"]
            self.point_ratio = settings["point_ratio"]
            self.size = max(2 * self.R, self.length)
            self.side_area = TWO_PI * self.R * self.length
            # Dr.Jit's copy, kernel data (a moved tube runs the kernels already compiled)
            self.jit = opaque_geometry(c0=c0, A=A, a=self.a, e1=self.e1, e2=self.e2, R=self.R, length=self.length,
                                       side_area=self.side_area)

        # -- per-receiver frame ----------------------------------------------------
        def context(self, r, nr):
            w = mi.Vector3f(r) - self.jit.c0
            axial = dr.dot(w, self.jit.a)
            q = w - self.jit.a * axial
            rho = dr.norm(q)
            phi_r = dr.atan2(dr.dot(q, self.jit.e2), dr.dot(q, self.jit.e1))
            q_hat = q / dr.maximum(rho, 1e-30)
            b_hat = dr.cross(self.jit.a, q_hat)
            ratio = dr.minimum(self.jit.R / dr.maximum(rho, 1e-30), 1.0)
            half = dr.safe_acos(ratio)
            return {"r": mi.Vector3f(r), "nr": mi.Vector3f(nr), "rel": self.jit.c0 - mi.Vector3f(r),
                    "phi0": phi_r - half, "half": half, "q_hat": q_hat, "b_hat": b_hat,
                    "rho": rho, "beta_max": dr.safe_asin(ratio),
                    "outside": rho > self.jit.R * (1 + 1e-6)}

        def _beta_point(self, ctx, s):
            """Cross-section of the band at s (uniform in β, the angle at the receiver from the
            direction to the axis): the surface point relative to the axis, the distance τ to
            it in the cross-section, and sqrt(R² − ρ² sin² β) = R × its cosine there."""
            sb, cb = dr.sincos((2.0 * s - 1.0) * ctx["beta_max"])
            rho = ctx["rho"]
            root = dr.safe_sqrt(dr.fma(-rho * rho, sb * sb, self.jit.R * self.jit.R))
            tau = (rho - self.jit.R) * (rho + self.jit.R) / dr.maximum(rho * cb + root, 1e-30)   # near hit, no cancellation
            x = ctx["q_hat"] * (rho - tau * cb) + ctx["b_hat"] * (tau * sb)
            return x, tau, root

        def jacobian(self, ctx, s):
            """|∂p/∂s| |∂p/∂t|: surface area per unit (s, t) at s."""
            if self.planar:
                return 2 * self.jit.R * self.jit.length
            if self.param == "phi":
                return 2 * ctx["half"] * self.jit.R * self.jit.length
            _, tau, root = self._beta_point(ctx, s)
            return 2 * ctx["beta_max"] * tau * self.jit.R / dr.maximum(root, 1e-30) * self.jit.length

        def parameter(self, ctx, local):
            """(s, t) of a surface point given relative to c0 (the inverse of ``point``)."""
            t = dr.dot(local, self.jit.a) / self.jit.length
            x = local - self.jit.a * dr.dot(local, self.jit.a)
            if self.param == "phi":
                # The angle from the band's centre, wrapped to [−π, π): a point a rounding error
                # outside an edge stays at that edge.
                phi = dr.atan2(dr.dot(x, self.jit.e2), dr.dot(x, self.jit.e1))
                off = phi - (ctx["phi0"] + ctx["half"])
                off = off - TWO_PI * dr.floor(off / TWO_PI + 0.5)
                s = (off + ctx["half"]) / dr.maximum(2 * ctx["half"], 1e-30)
            else:
                v = x - ctx["q_hat"] * ctx["rho"]
                beta = dr.atan2(dr.dot(v, ctx["b_hat"]), -dr.dot(v, ctx["q_hat"]))
                s = 0.5 * (beta / dr.maximum(ctx["beta_max"], 1e-30) + 1.0)
            return dr.clip(s, 0.0, 1.0), t

        def point(self, ctx, s, t):
            """Surface point (relative to the receiver) and its normal."""
            if self.planar:
                return (ctx["rel"] + self.jit.A * t + ctx["b_hat"] * ((2 * s - 1) * self.jit.R)), ctx["q_hat"]
            if self.param == "beta":
                x, _, _ = self._beta_point(ctx, s)
                return ctx["rel"] + self.jit.A * t + x, x / self.jit.R
            phi = ctx["phi0"] + 2 * ctx["half"] * s
            sn, cs = dr.sincos(phi)
            normal = self.jit.e1 * cs + self.jit.e2 * sn
            return ctx["rel"] + self.jit.A * t + normal * self.jit.R, normal

        def leaf_area(self, ctx, s0, s1, t0, t1):
            width = 2 * self.jit.R if self.planar else 2 * ctx["half"] * self.jit.R
            return width * (s1 - s0) * self.jit.length * (t1 - t0)

        def _chord(self, ctx, s0, s1, t0, t1):
            return [self.point(ctx, s, t)[0] for s, t in ((s0, t0), (s1, t0), (s1, t1), (s0, t1))]

        @staticmethod
        def _triangle(a, b, c):
            num = dr.abs(dr.dot(a, dr.cross(b - a, c - a)))
            la, lb, lc = dr.norm(a), dr.norm(b), dr.norm(c)
            den = la * lb * lc + dr.dot(a, b) * lc + dr.dot(a, c) * lb + dr.dot(b, c) * la
            return 2.0 * dr.atan2(num, den)

        def solid_angle(self, ctx, s0, s1, t0, t1):
            """Solid angle of the element's chord rectangle (the element itself in planar mode)."""
            p = self._chord(ctx, s0, s1, t0, t1)
            return self._triangle(p[0], p[1], p[2]) + self._triangle(p[0], p[2], p[3])

        def weight(self, ctx, omega, s0, s1, t0, t1):
            c, _ = self.point(ctx, 0.5 * (s0 + s1), 0.5 * (t0 + t1))
            dist = dr.norm(c)
            p = self._chord(ctx, s0, s1, t0, t1)
            half_diag = 0.5 * dr.norm(p[2] - p[0])
            cos_r = dr.maximum(dr.dot(ctx["nr"], c) / dist, 0.1 * dr.minimum(half_diag / dist, 1.0))
            has_normal = dr.squared_norm(ctx["nr"]) > 0
            return omega * dr.select(has_normal, dr.clip(cos_r, 1e-4, 1.0), 1.0)

        def is_leaf(self, ctx, omega, s0, s1, t0, t1, depth):
            p = self._chord(ctx, s0, s1, t0, t1)
            size = dr.maximum(dr.norm(p[1] - p[0]), self.jit.length * (t1 - t0))
            c, _ = self.point(ctx, 0.5 * (s0 + s1), 0.5 * (t0 + t1))
            small = size * self.point_ratio < dr.norm(c)
            return (depth >= self.max_depth) | ((depth == 0) & small) | (small & (omega < self.threshold))

        def descend(self, ctx, xi=None, target=None, active=True):
            """As PlanarSource.descend (the same walk), over (s, t), midpoint cuts of the longer
            chord side. Returns (s0, s1, t0, t1, prob, depth, x, y)."""
            zero, one = mi.Float(0.0), mi.Float(1.0)
            go = mi.Bool(active) & ctx["outside"] & ~self.is_leaf(ctx, mi.Float(0.0), zero, one, zero, one,
                                                                  mi.UInt32(0))

            def split(omega, s0, s1, t0, t1):
                p = self._chord(ctx, s0, s1, t0, t1)
                along_s = dr.norm(p[1] - p[0]) >= self.jit.length * (t1 - t0)
                cut = dr.select(along_s, 0.5 * (s0 + s1), 0.5 * (t0 + t1))
                lo = (s0, dr.select(along_s, cut, s1), t0, dr.select(along_s, t1, cut))
                hi = (dr.select(along_s, cut, s0), s1, dr.select(along_s, t0, cut), t1)
                om_lo, om_hi = self.solid_angle(ctx, *lo), self.solid_angle(ctx, *hi)
                w_lo, w_hi = self.weight(ctx, om_lo, *lo), self.weight(ctx, om_hi, *hi)
                total = w_lo + w_hi
                p_lo = dr.clip(dr.select(total > 0, w_lo / dr.maximum(total, 1e-38), 0.5), 1e-6, 1.0 - 1e-6)
                return along_s, cut, om_lo, om_hi, p_lo

            return descend_bintree(split, lambda omega, s0, s1, t0, t1, depth: self.is_leaf(ctx, omega, s0, s1, t0, t1,
                                                                                            depth),
                                   go, mi.Float(0.0), xi, target)

        def corner_fit(self, ctx, s0, s1, t0, t1, depth):
            """Bilinear fit, at the leaf's corners, of the integrand per unit (s, t): cos α cos θ /
            d² times the area per unit (s, t); with β this is cos α τ² / d³, bounded at the
            silhouettes (uniform for a root leaf)."""
            def fit(s0, s1, t0, t1):
                values = []
                for s, t in ((s0, t0), (s1, t0), (s0, t1), (s1, t1)):
                    p, n = self.point(ctx, s, t)
                    inv = dr.rsqrt(dr.squared_norm(p))
                    has_normal = dr.squared_norm(ctx["nr"]) > 0
                    cos_r = dr.select(has_normal, dr.maximum(dr.dot(ctx["nr"], p) * inv, 0.0), 1.0)
                    if self.param == "beta" and not self.planar:
                        _, tau, _ = self._beta_point(ctx, s)
                        values.append(cos_r * tau * tau * inv * inv * inv)
                    else:
                        values.append(cos_r * dr.maximum(-dr.dot(n, p) * inv, 0.0) * inv * inv)
                return tuple(normalised_fit(values))

            def uniform(s0, s1, t0, t1):
                one = mi.Float(1.0)
                return one, one, one, one

            return dr.if_stmt(args=(s0, s1, t0, t1), cond=depth > 0, true_fn=fit, false_fn=uniform,
                              label="tube_fit")

    @shares_luminaire
    class PhotometricCylinder(mi.Emitter):
        def __init__(self, props):
            super().__init__(props)
            self.m_flags = mi.EmitterFlags.Surface
            self.caps = bool(props.get("caps", False))
            solid_props = props
            old = props.get("mode", None) if "mode" in props else None
            if old in ("exact", "planar"):
                warnings.warn(f"{PLUGIN}: 'mode' for the sampling is deprecated, use sampling=\"{old}\" "
                              "('mode' is the reconstruction's, as on the other emitters)", DeprecationWarning,
                              stacklevel=2)
                solid_props = {k: props[k] for k in props.keys() if k != "mode"}
            self.mode = old if old in ("exact", "planar") else choice(props, PLUGIN, "sampling", ("exact", "planar"),
                                                                        "exact")
            self.settings = subdivision_settings(props, PLUGIN)
            solid_settings = reconstruction_settings(solid_props, PLUGIN)
            mode_solid = renamed(props, PLUGIN, "mode_solid", "mode")
            if mode_solid is not None:
                solid_settings["mode"] = choice({"mode": mode_solid}, PLUGIN, "mode_solid", ("baked", "kernel"), "baked")
            load_emission(self, props, PLUGIN, solid_settings)
            self.tube = None

        # -- geometry, read from the shape on first use ------------------------------
        def _geo(self):
            if self.tube is None:
                checked_at_first_use(self, self._read_shape, self._stand_in)
            return self.tube

        def _read_shape(self):
            shape = self.get_shape()
            if shape.class_name() != "Cylinder":
                raise plugin_error(PLUGIN, "shape", f"must be a cylinder (the shape it is nested in), "
                                                    f"not a {shape.class_name().lower()}")
            mat = mi.traverse(shape)["to_world"].matrix
            m = np.array([[float(mat[i][j][0]) for j in range(4)] for i in range(4)])
            lin = m[:3, :3]
            e1, e2, A = lin[:, 0], lin[:, 1], lin[:, 2]
            r1, r2 = np.linalg.norm(e1), np.linalg.norm(e2)
            if not (r1 > 0 and abs(r1 - r2) <= 1e-5 * r1 and abs(np.dot(e1, e2)) <= 1e-5 * r1 * r2
                    and abs(np.dot(e1, A)) <= 1e-5 * r1 * np.linalg.norm(A) and np.linalg.norm(A) > 0):
                raise plugin_error(PLUGIN, "shape", "must be a circular, unsheared cylinder (equal x/y scale, "
                                                    "no shear)")
            self._set_tube(m[:3, 3], A, e1, e2)

        def _set_tube(self, c0, A, e1, e2):
            self.tube = Tube(c0, A, e1, e2, self.settings, self.mode == "planar")
            t = self.tube
            self.frame_rows = opaque_rows(np.stack([t.a, np.cross(t.e1, t.a), t.e1]))     # world → luminaire
            self.cap_sources = []
            if self.caps:
                for center, normal in ((t.c0, -t.a), (t.c0 + t.A, t.a)):
                    o = center - t.R * (t.e1 + t.e2)
                    self.cap_sources.append(PlanarSource(o, 2 * t.R * t.e1, 2 * t.R * t.e2, normal, disk=True,
                                                         **self.settings))

        def _stand_in(self):
            self._set_tube(np.zeros(3), np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))

        # -- what photometric_direct walks (its public interface) ------------------------
        walk_kind = "tube"

        def walk_geometry(self):
            """The tube's geometry and its caps' (``subdivision.PlanarSource``, empty without caps)."""
            return self._geo(), self.cap_sources

        def walk_radiance(self, si, w, cos_s):
            """Radiance toward the unit world direction w (uniform over the tube and its caps)."""
            return self._radiance(si, w, mi.Bool(True))

        # -- radiance ----------------------------------------------------------------
        def _projected_area(self, w):
            t = self.tube
            cos_psi = dr.dot(w, t.jit.a)
            sin_psi = dr.safe_sqrt(1.0 - cos_psi * cos_psi)
            side = 2 * t.jit.R * t.jit.length * dr.maximum(sin_psi, self.grazing_cos)
            if self.caps:
                side = 2 * t.jit.R * t.jit.length * sin_psi + math.pi * t.jit.R * t.jit.R * dr.abs(cos_psi)
            return side

        def _radiance(self, si, w, active):
            """Radiance toward the unit world direction w (the same over the whole tube)."""
            if self.luminaire is None:
                return self.radiance.eval(si, active) * self.scale
            candela = self.solid.evaluate(to_frame(mi, dr, self.frame_rows, w))
            return self.intensity.eval(si, active) * (self.scale * self.color_norm * candela / self._projected_area(w))

        def _si(self, wavelengths):
            si = dr.zeros(mi.SurfaceInteraction3f)
            si.wavelengths = wavelengths
            return si

        # -- light sampling -------------------------------------------------------------
        def _side_sample(self, ctx, xi):
            t = self._geo()
            s0, s1, t0, t1, prob, depth, x, y = t.descend(ctx, xi=xi)
            f00, f10, f01, f11 = t.corner_fit(ctx, s0, s1, t0, t1, depth)
            sv = PlanarSource._sample_linear(y, f00 + f10, f01 + f11)
            su = PlanarSource._sample_linear(x, dr.lerp(f00, f01, sv), dr.lerp(f10, f11, sv))
            fit = PlanarSource._bilinear_density(f00, f10, f01, f11, su, sv)
            s, tt = dr.fma(s1 - s0, su, s0), dr.fma(t1 - t0, sv, t0)
            rel, normal = t.point(ctx, s, tt)
            density = prob * fit / ((s1 - s0) * (t1 - t0) * t.jacobian(ctx, s))
            return rel, normal, density

        def _side_pdf(self, ctx, rel):
            """Area density of the side sampler at the point rel (from the receiver)."""
            t = self.tube
            if t.planar:
                # The direction's point on the virtual rectangle through the axis.
                d = rel
                lam = dr.dot(ctx["rel"], ctx["q_hat"]) / dr.dot(d, ctx["q_hat"])
                rel = d * lam
            local = rel - ctx["rel"]
            if t.planar:
                tt = dr.dot(local, t.jit.a) / t.jit.length
                s = 0.5 * (dr.dot(local, ctx["b_hat"]) / t.jit.R + 1.0)
            else:
                s, tt = t.parameter(ctx, local)
            s0, s1, t0, t1, prob, depth, _, _ = t.descend(ctx, target=(s, tt))
            f00, f10, f01, f11 = t.corner_fit(ctx, s0, s1, t0, t1, depth)
            su = dr.clip((s - s0) / (s1 - s0), 0.0, 1.0)
            sv = dr.clip((tt - t0) / (t1 - t0), 0.0, 1.0)
            fit = PlanarSource._bilinear_density(f00, f10, f01, f11, su, sv)
            # The planar rectangle (2R wide through the axis) is narrower than the tube's silhouette:
            # directions past its sides, which hit the tube, are never sampled.
            inside = ((s >= -1e-6) & (s <= 1.0 + 1e-6) & (tt >= -1e-6) & (tt <= 1.0 + 1e-6)) if t.planar else mi.Bool(True)
            return rel, dr.select(inside, prob * fit / ((s1 - s0) * (t1 - t0) * t.jacobian(ctx, s)), 0.0)

        def _part_weights(self, ctx, it):
            """Estimated contributions of the side and of each cap (for choosing one)."""
            t = self.tube
            om = t.solid_angle(ctx, mi.Float(0.0), mi.Float(1.0), mi.Float(0.0), mi.Float(1.0))
            zero, one = mi.Float(0.0), mi.Float(1.0)
            weights = [dr.select(ctx["outside"], t.weight(ctx, om, zero, one, zero, one), 0.0)]
            for cap in self.cap_sources:
                rel = cap.jit.o - mi.Vector3f(it.p)
                h = cap.height(it.p)
                omega = cap.root_solid_angle(rel, h) * (math.pi / 4)
                zero, one = mi.Float(0.0), mi.Float(1.0)
                weights.append(dr.select(h > 0, cap._weight(rel, mi.Vector3f(it.n), omega, zero, one, zero, one), 0.0))
            return weights

        def sample_direction(self, it, sample, active=True):
            t = self._geo()
            ctx = t.context(it.p, it.n)
            weights = self._part_weights(ctx, it)
            total = sum(weights[1:], weights[0])
            x = mi.Float(sample.x)
            rel, normal, density = self._side_sample(ctx, (x, mi.Float(sample.y))) if not self.cap_sources else (None,) * 3
            is_cap = mi.Bool(False)
            if self.cap_sources:
                # Choose a part by its share, reusing sample.x, then sample it.
                p_side = weights[0] / dr.maximum(total, 1e-38)
                p_c0 = weights[1] / dr.maximum(total, 1e-38)
                pick_side = x < p_side
                pick_c0 = ~pick_side & (x < p_side + p_c0)
                lo = dr.select(pick_side, 0.0, dr.select(pick_c0, p_side, p_side + p_c0))
                width = dr.select(pick_side, p_side, dr.select(pick_c0, p_c0, 1.0 - p_side - p_c0))
                x = dr.clip((x - lo) / dr.maximum(width, 1e-30), 0.0, 0.99999994)
                rel, normal, density = self._side_sample(ctx, (x, mi.Float(sample.y)))
                density *= p_side
                for k, cap in enumerate(self.cap_sources):
                    chosen = ~pick_side & (pick_c0 if k == 0 else ~pick_c0)
                    u0, u1, v0, v1, prob, depth, xi = cap.descend(it.p, it.n, xi=(x, mi.Float(sample.y)), active=chosen)
                    u, v, dens, inside = cap.sample_in_leaf(it.p, it.n, u0, u1, v0, v1, depth, xi)
                    cap_rel = mi.Vector3f(cap.point(u, v) - it.p)
                    share = p_c0 if k == 0 else 1.0 - p_side - p_c0
                    rel = dr.select(chosen, cap_rel, rel)
                    normal = dr.select(chosen, cap.jit.n, normal)
                    density = dr.select(chosen, dr.select(inside, prob * dens * share, 0.0), density)
                    is_cap |= chosen
            dist = dr.norm(rel)
            w = rel / dist
            cos_s = -dr.dot(w, normal)
            ok = mi.Bool(active) & (density > 0) & (cos_s > 0) & (dist > 0) & (total > 0)
            end_dist = dist
            if t.planar:
                end_dist = self._tube_hit(it.p, w, dist)
            ds = direction_sample(mi, dr, self, it, mi.Vector3f(it.p) + w * end_dist, normal, mi.Point2f(0.0), w, end_dist,
                                  dr.select(ok, density * dist * dist / cos_s, 0.0), is_cap)
            radiance = self._radiance(self._si(it.wavelengths), -w, ok)
            weight = radiance * cos_s / dr.maximum(density * dist * dist, 1e-30)
            return ds, dr.select(ok, weight, 0.0)

        def _tube_hit(self, p, w, fallback):
            """Distance along w from p to the tube's surface (planar mode's shadow-ray end)."""
            t = self.tube
            o = mi.Vector3f(p) - t.jit.c0
            o_perp = o - t.jit.a * dr.dot(o, t.jit.a)
            w_perp = w - t.jit.a * dr.dot(w, t.jit.a)
            A = dr.squared_norm(w_perp)
            B = dr.dot(o_perp, w_perp)
            C = dr.squared_norm(o_perp) - t.jit.R * t.jit.R
            disc = B * B - A * C
            hit = (-B - dr.safe_sqrt(disc)) / dr.maximum(A, 1e-30)
            return dr.select((disc > 0) & (hit > 0) & (hit < fallback), hit, fallback)

        def pdf_direction(self, it, ds, active=True):
            """BSDF rays only ever hit the side (the caps are no geometry)."""
            t = self._geo()
            ctx = t.context(it.p, it.n)
            rel = mi.Vector3f(ds.p - it.p)
            rel, density = self._side_pdf(ctx, rel)
            if self.cap_sources:
                weights = self._part_weights(ctx, it)
                total = sum(weights[1:], weights[0])
                density *= weights[0] / dr.maximum(total, 1e-38)
            dist2 = dr.squared_norm(rel)
            w = rel * dr.rsqrt(dist2)
            if t.planar:
                cos_s = dr.abs(dr.dot(w, ctx["q_hat"]))
            else:
                local = rel - ctx["rel"]
                radial = local - t.jit.a * dr.dot(local, t.jit.a)
                cos_s = -dr.dot(w, radial / t.jit.R)
            ok = mi.Bool(active) & ctx["outside"] & (cos_s > 0)
            return dr.select(ok, density * dist2 / dr.maximum(cos_s, 1e-30), 0.0)

        def eval_direction(self, it, ds, active=True):
            return dr.select(active & (dr.dot(ds.d, ds.n) < 0), self._radiance(self._si(it.wavelengths), -ds.d, active), 0.0)

        def eval(self, si, active=True):
            self._geo()
            front = mi.Frame3f.cos_theta(si.wi) > 0
            return dr.select(active & front, self._radiance(si, si.to_world(si.wi), active), 0.0)

        # -- emission sampling ---------------------------------------------------------
        def _surface_point(self, sample, with_caps):
            """A point uniform by area on the side (and the caps), its normal, and the area."""
            t = self._geo()
            area = t.jit.side_area + (2 * math.pi * t.jit.R * t.jit.R if with_caps else 0.0)
            x = mi.Float(sample.x)
            phi = TWO_PI * mi.Float(sample.y)
            sn, cs = dr.sincos(phi)
            radial = t.jit.e1 * cs + t.jit.e2 * sn
            if not with_caps:
                return mi.Point3f(t.jit.c0 + t.jit.A * x + radial * t.jit.R), radial, area
            side_share = t.jit.side_area / area
            on_side = x < side_share
            xs = x / side_share
            xc = (x - side_share) / (1 - side_share)
            top = xc >= 0.5
            rr = t.jit.R * dr.sqrt(dr.select(top, 2 * xc - 1, 2 * xc))
            p_side = t.jit.c0 + t.jit.A * xs + radial * t.jit.R
            p_cap = t.jit.c0 + t.jit.A * dr.select(top, 1.0, 0.0) + radial * rr
            n_cap = t.jit.a * dr.select(top, 1.0, -1.0)
            return (mi.Point3f(dr.select(on_side, p_side, p_cap)), dr.select(on_side, radial, n_cap), area)

        def sample_position(self, time, sample, active=True):
            p, n, area = self._surface_point(sample, with_caps=False)      # what the camera can see
            ps = dr.zeros(mi.PositionSample3f)
            ps.p, ps.n, ps.time = p, mi.Normal3f(n), time
            ps.pdf = dr.rcp(area)
            ps.delta = mi.Bool(False)
            return ps, dr.select(active, area, 0.0)

        def pdf_position(self, ps, active=True):
            return dr.select(active, dr.rcp(self._geo().jit.side_area), 0.0)

        def sample_ray(self, time, wavelength_sample, spatial_sample, direction_sample, active=True):
            p, n, area = self._surface_point(spatial_sample, with_caps=bool(self.caps))
            texture = self.radiance if self.luminaire is None else self.intensity
            wavelengths, weight = texture.sample_spectrum(self._si(dr.zeros(mi.SurfaceInteraction3f).wavelengths),
                                                          shifted(wavelength_sample), active)
            if self.luminaire is None:
                d = mi.Frame3f(n).to_world(mi.warp.square_to_cosine_hemisphere(direction_sample))
                weight = weight * (self.scale * math.pi * area)
            else:
                local, pdf = self.sampler.sample(direction_sample)
                d = dr.normalize(from_frame(mi, dr, self.frame_rows, local))
                cos_s = dr.dot(d, n)
                candela = self.solid.evaluate(local)
                value = candela / self._projected_area(d) * dr.maximum(cos_s, 0.0) * area
                weight = weight * (self.scale * self.color_norm * dr.select(pdf > 0, value / pdf, 0.0))
            return mi.Ray3f(offset_origin(mi, dr, p, n, d), d, time, wavelengths), dr.select(active, weight, 0.0)

        def sample_wavelengths(self, si, sample, active=True):
            """Wavelengths and the radiance toward world-space ``si.wi`` (ptracer)."""
            self._geo()
            texture = self.radiance if self.luminaire is None else self.intensity
            wavelengths, weight = texture.sample_spectrum(si, shifted(sample), active)
            if self.luminaire is None:
                return wavelengths, weight * self.scale
            norm2 = dr.squared_norm(si.wi)
            w = si.wi * dr.rsqrt(dr.maximum(norm2, 1e-30))
            candela = self.solid.evaluate(to_frame(mi, dr, self.frame_rows, w))
            return wavelengths, weight * (self.scale * self.color_norm) * dr.select(norm2 > 0, candela / self._projected_area(w), 0.0)

        def bbox(self):
            return self.get_shape().bbox()

        def traverse(self, callback):
            super().traverse(callback)
            put_emission(self, callback)

        def parameters_changed(self, keys):
            checked_scale(self, PLUGIN, keys)
            checked_emission(self, PLUGIN, keys, "intensity")
            checked_emission(self, PLUGIN, keys, "radiance")
            reload_file(self, PLUGIN, keys)
            if not keys or "parent" in keys:
                recheck_after_edit(self)
                self.tube = None               # the shape moved: read its geometry again at next use
            self.color_norm = color_norm(mi, dr, self)
            dr.make_opaque(self.scale)
            super().parameters_changed(keys)

        def to_string(self):
            return (f"PhotometricCylinder[filename=\"{self.filename or 'Lambertian'}\", mode={self.mode}, "
                    f"caps={self.caps}]")

    return PhotometricCylinder
