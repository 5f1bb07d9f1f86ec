"""``photometric_area``: a rectangle or disk luminaire, Lambertian or photometric.

Nest it in a Mitsuba ``rectangle`` or ``disk`` shape; it emits on the shape's normal side.

Parameters
----------
filename : string, optional
    IES LM-63 or EULUMDAT file. Without it the source is Lambertian with ``radiance``.
radiance : float | rgb | spectrum, default 1
    Lambertian radiance in cd/m² (used when there is no file).
intensity : float | rgb | spectrum, default 1
    Colour / spectral multiplier of the file's candela.
scale : float, default 1
    Overall multiplier (differentiable).
threshold_sr : float, default 0.02
    Solid angle below which an element (that is also small against its distance) is a
    point source.
subdivision_depth : int, default 20
    Deepest bintree level (``max_depth``, its old name, is deprecated).
split : string, default "midpoint"
    Where an element is cut: ``"midpoint"`` of its longer side, or ``"solid_angle"``
    (the published equal-solid-angle cut; measured 2-5x noisier at equal spp and
    slower, see the README).
point_ratio : float, default 5
    An element is a point when distance > point_ratio × its size; beyond point_ratio
    source sizes the source is one element: sampled like a point, no subdivision.
grazing_cos : float, default 0.01
    Photometric radiance is I(ω) / (A cos θ); it is capped at cos θ = grazing_cos so
    a file that does not vanish at γ = 90° stays finite. Within 0.57° of grazing the
    emitted intensity is I(ω)·cos θ / grazing_cos. Lambertian sources are exact.
tilt_deg, levels, tolerance, mode, method, resolution
    Reconstruction settings, as for ``photometric_point``.

Frame: the luminaire frame of ``photometric_point``: nadir (γ = 0) is the shape's normal
(local +Z), C = 0° is the shape's local +X, C = 90° its local −Y. A small rectangle and
a ``photometric_point`` with the same ``to_world`` have the same far field.

Sampling: ``sample_direction`` descends the solid-angle bintree of
``emitters.subdivision`` (probability ∝ Ω·cos α per child), then draws a point in the
leaf; ``pdf_direction`` walks the same tree, so the pdf is exact and every integrator
(path, direct, volpath, prb, ptracer) stays unbiased with MIS. The emitter reads the
shape's ``to_world`` when first used, and again after the shape is edited (``mi.traverse``).
"""

import math
import warnings

import numpy as np

import photometry


PLUGIN = "photometric_area"
PARAMETERS = ("filename", "radiance", "intensity", "raw_intensity", "scale", "threshold_sr", "subdivision_depth", "split",
              "point_ratio", "grazing_cos", "tilt_deg", "levels", "tolerance", "mode", "method", "resolution")          # what the docstring lists (the CLI suggests from these)


def define(mi, dr):
    from .common import (checked_emission, checked_scale, checked_at_first_use, color_norm, direction_sample, from_frame, load_emission,
                         luminaire_frame, offset_origin, opaque_rows, plugin_error, put_emission,
                         recheck_after_edit, reload_file, shares_luminaire, spectral_tools,
                         subdivision_settings, to_frame)
    from .subdivision import PlanarSource

    shifted = spectral_tools(mi, dr)

    @shares_luminaire
    class PhotometricArea(mi.Emitter):
        def __init__(self, props):
            super().__init__(props)
            self.m_flags = mi.EmitterFlags.Surface
            self.settings = subdivision_settings(props, PLUGIN, splits=("midpoint", "solid_angle"))
            load_emission(self, props, PLUGIN)
            if self.luminaire is not None:
                self._warn_upward()
            self.source = None

        def _warn_upward(self):
            model = self.luminaire.model
            up = model.flux_above_horizon()
            total = max(model.flux(), 1e-30)
            if up > 0.01 * total:
                warnings.warn(f"{self.filename}: {100 * up / total:.1f} % of the flux is above the horizon "
                              "(γ > 90°); a one-sided area source does not emit it", photometry.PhotometryWarning)

        # -- geometry, read from the shape on first use ------------------------------
        def _geo(self):
            if self.source is None:
                checked_at_first_use(self, self._read_shape, self._stand_in)
            return self.source

        def _read_shape(self):
            shape = self.get_shape()
            kind = shape.class_name()
            if kind not in ("Rectangle", "Disk"):
                raise plugin_error(PLUGIN, "shape", f"must be a rectangle or disk (the shape it is nested in), "
                                                    f"not a {kind.lower()}")
            # Entry by entry: converting the whole matrix scatters, which symbolic
            # regions (where this first runs) forbid.
            mat = mi.traverse(shape)["to_world"].matrix
            m = np.array([[float(mat[i][j][0]) for j in range(4)] for i in range(4)])
            lin = m[:3, :3]
            o = lin @ np.array([-1.0, -1.0, 0.0]) + m[:3, 3]
            U, V = lin @ np.array([2.0, 0.0, 0.0]), lin @ np.array([0.0, 2.0, 0.0])
            if not abs(np.linalg.det(lin)) > 0:
                raise photometry.PhotometryError(
                    f"photometric area source has zero or invalid area (|U×V| = {np.linalg.norm(np.cross(U, V)):g})")
            normal = np.linalg.inv(lin).T @ np.array([0.0, 0.0, 1.0])
            self.source = PlanarSource(o, U, V, normal, disk=(kind == "Disk"), **self.settings)
            self.frame_rows = opaque_rows(luminaire_frame(lin))       # world → luminaire

        def _stand_in(self):
            self.source = PlanarSource(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]),
                                       **self.settings)
            self.frame_rows = opaque_rows(np.eye(3))

        # -- what photometric_direct walks (its public interface) ------------------------
        walk_kind = "planar"

        def walk_geometry(self):
            """The source's world geometry (``subdivision.PlanarSource``)."""
            return self._geo()

        def walk_radiance(self, si, w, cos_s):
            """Radiance toward the unit world direction w from the source's side (cos_s = cos θ)."""
            return self._radiance(si, w, cos_s, mi.Bool(True))

        def _local(self, w):
            return to_frame(mi, dr, self.frame_rows, w)

        def _to_world(self, v):
            return from_frame(mi, dr, self.frame_rows, v)

        def _radiance_cos(self, si, w, cos_s, active):
            """Radiance × cos θ toward unit world direction w (cos_s = cos θ at the source)."""
            if self.luminaire is None:
                return self.radiance.eval(si, active) * (self.scale * dr.maximum(cos_s, 0.0))
            candela = self.solid.evaluate(self._local(w))
            cap = dr.minimum(1.0, cos_s / self.grazing_cos)
            value = self.intensity.eval(si, active) * (self.scale * self.color_norm * candela * cap * self.source.jit.inv_area)
            return dr.select(cos_s > 0, value, 0.0)

        def _radiance(self, si, w, cos_s, active):
            if self.luminaire is None:
                return dr.select(cos_s > 0, self.radiance.eval(si, active) * self.scale, 0.0)
            return self._radiance_cos(si, w, cos_s, active) / dr.maximum(cos_s, self.grazing_cos)

        def _si(self, wavelengths, p, uv):
            si = dr.zeros(mi.SurfaceInteraction3f)
            si.wavelengths = wavelengths
            si.p = p
            si.uv = uv
            return si

        # -- direct sampling -----------------------------------------------------------
        def sample_direction(self, it, sample, active=True):
            src = self._geo()
            u, v, p, w, dist, cos_s, area_pdf, ok = src.sample_point(it.p, it.n, (sample.x, sample.y), active)
            ds = direction_sample(mi, dr, self, it, p, src.jit.n, mi.Point2f(u, v), w, dist,
                                  dr.select(ok, area_pdf * dist * dist / cos_s, 0.0), False)
            si = self._si(it.wavelengths, p, ds.uv)
            weight = self._radiance_cos(si, -w, cos_s, ok) / (area_pdf * dist * dist)
            return ds, dr.select(ok, weight, 0.0)

        def pdf_direction(self, it, ds, active=True):
            return self._geo().pdf_point(it.p, it.n, ds.p, active)

        def eval_direction(self, it, ds, active=True):
            src = self._geo()
            cos_s = -dr.dot(ds.d, src.jit.n)
            si = self._si(it.wavelengths, ds.p, ds.uv)
            return dr.select(active, self._radiance(si, -ds.d, cos_s, active), 0.0)

        def eval(self, si, active=True):
            self._geo()                      # the luminaire frame, read from the shape
            cos_s = mi.Frame3f.cos_theta(si.wi)
            w = si.to_world(si.wi)
            return dr.select(active, self._radiance(si, w, cos_s, active), 0.0)

        # -- emission sampling (light tracing) ---------------------------------------
        def _sample_point(self, sample):
            src = self._geo()
            if src.disk:
                d = mi.warp.square_to_uniform_disk_concentric(sample)
                return 0.5 + 0.5 * d.x, 0.5 + 0.5 * d.y
            return sample.x, sample.y

        def sample_position(self, time, sample, active=True):
            src = self._geo()
            u, v = self._sample_point(sample)
            ps = dr.zeros(mi.PositionSample3f)
            ps.p = src.point(u, v)
            ps.n = mi.Normal3f(src.jit.n)
            ps.uv = mi.Point2f(u, v)
            ps.time = time
            ps.pdf = src.jit.inv_area
            ps.delta = mi.Bool(False)
            return ps, dr.select(active, src.jit.area, 0.0)

        def pdf_position(self, ps, active=True):
            return dr.select(active, self._geo().jit.inv_area, 0.0)

        def sample_ray(self, time, wavelength_sample, spatial_sample, direction_sample, active=True):
            src = self._geo()
            u, v = self._sample_point(spatial_sample)
            p = src.point(u, v)
            si = self._si(dr.zeros(mi.SurfaceInteraction3f).wavelengths, p, mi.Point2f(u, v))
            texture = self.radiance if self.luminaire is None else self.intensity
            wavelengths, weight = texture.sample_spectrum(si, shifted(wavelength_sample), active)
            if self.luminaire is None:
                local = mi.warp.square_to_cosine_hemisphere(direction_sample)
                weight = weight * (self.scale * math.pi * src.jit.area)
            else:
                local, pdf = self.sampler.sample(direction_sample)
                cos_s = local.z
                cap = dr.minimum(1.0, cos_s / self.grazing_cos)
                value = self.solid.evaluate(local) * cap * dr.select((pdf > 0) & (cos_s > 0), dr.rcp(pdf), 0.0)
                weight = weight * (self.scale * self.color_norm * value)
            d = dr.normalize(self._to_world(local))
            ray = mi.Ray3f(offset_origin(mi, dr, p, src.jit.n, d), d, time, wavelengths)
            return ray, dr.select(active, weight, 0.0)

        def sample_wavelengths(self, si, sample, active=True):
            """Wavelengths and the radiance toward world-space ``si.wi`` (ptracer)."""
            src = self._geo()
            texture = self.radiance if self.luminaire is None else self.intensity
            wavelengths, weight = texture.sample_spectrum(si, shifted(sample), active)
            if self.luminaire is None:
                return wavelengths, weight * self.scale
            norm2 = dr.squared_norm(si.wi)
            w = si.wi * dr.rsqrt(dr.maximum(norm2, 1e-30))
            cos_s = dr.dot(w, src.jit.n)
            candela = self.solid.evaluate(self._local(w))
            radiance = candela * dr.minimum(1.0, cos_s / self.grazing_cos) * src.jit.inv_area / (
                dr.maximum(cos_s, self.grazing_cos))
            return wavelengths, weight * (self.scale * self.color_norm) * dr.select((norm2 > 0) & (cos_s > 0), radiance, 0.0)

        def bbox(self):
            src = self._geo()
            corners = np.array([src.o, src.o + src.U, src.o + src.V, src.o + src.U + src.V])
            lo, hi = corners.min(axis=0), corners.max(axis=0)
            return mi.ScalarBoundingBox3f(mi.ScalarPoint3f(*lo.tolist()), mi.ScalarPoint3f(*hi.tolist()))

        # -- parameters ----------------------------------------------------------------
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
                self.source = None               # the shape moved: read its geometry again at next use
            self.color_norm = color_norm(mi, dr, self)
            dr.make_opaque(self.scale)
            super().parameters_changed(keys)

        def to_string(self):
            source = self.filename or "Lambertian"
            return (f"PhotometricArea[filename=\"{source}\", threshold_sr={self.settings['threshold_sr']}, "
                    f"subdivision_depth={self.settings['max_depth']}, point_ratio={self.settings['point_ratio']}]")

    return PhotometricArea
