"""``photometric_point``: a point luminaire with a measured intensity distribution.

Parameters
----------
filename : string, optional
    IES LM-63 or EULUMDAT file (resolved like every Mitsuba file parameter).
    Without it the emitter is an isotropic point of ``intensity`` candela.
intensity : float | rgb | spectrum, default 1
    With a file, the luminaire's colour: normalised to unit luminance, so a warm
    tint keeps the file's candela (``raw_intensity=true``: the multiplier as given).
    Without a file, the isotropic intensity in candela.
raw_intensity : bool, default false
    Use ``intensity`` as a raw multiplier of the file's candela.
scale : float, default 1
    Overall multiplier (differentiable).
tilt_deg : float, default 0
    Lamp tilt for the file's TILT table.
levels, tolerance, mode, method, resolution
    Reconstruction settings (see ``photometry.reconstruct``); ``mode`` is
    ``"baked"`` (default: one texture lookup per sample) or ``"kernel"``.
opening : string, default "file"
    The luminous opening shown to cameras under ``photometric_openings`` and to glare
    calculations (``photometric glare``), with luminance I(ω) / A_proj(ω): ``"file"`` (as the
    file states it; a sphere of 0.1 m, with a warning, where it states none), ``"none"``, or
    ``"rectangle"``, ``"disk"``, ``"box"``, ``"vertical_cylinder"``, ``"horizontal_cylinder_x"``,
    ``"horizontal_cylinder_y"``, ``"sphere"`` with ``opening_width`` (along C0–C180, local X),
    ``opening_length`` (C90–C270, local Y), ``opening_height`` (local Z) in metres. The opening
    lights the scene only in the near field (``near_field``); elsewhere the point does.
near_field : bool, default false
    Light receivers closer than ``near_field_ratio`` × the opening's largest dimension from the
    opening itself (the lighting "five-times rule": nearer than that a point source's
    inverse-square law is off by more than about 1 %): a light sample there is a point on the
    opening (uniform by area) emitting L(ω) = I(ω) / A_proj(ω), so the opening's own near field;
    farther away, the point. Light tracing (``ptracer``) then starts its rays on the opening, and
    ``photometric_direct`` integrates the opening with a fixed quadrature (Gauss–Legendre
    16 × 16 over a rectangle or disk, 256 points elsewhere), its visibility that of the
    luminaire's centre. Needs an opening (the one the luminaire is loaded with: a file edited
    through ``mi.traverse`` keeps it).
near_field_ratio : float, default 5
    The distance, in opening sizes, within which ``near_field`` uses the opening.
to_world : transform
    Placement. Local frame: the luminaire's nadir (γ = 0) is +Z, so
    ``<lookat origin="luminaire" target="floor point"/>`` aims it; C = 0° is +X
    and C grows counterclockwise seen from above (LM-63), so C = 90° is −Y. The
    frame is orthonormalised (``common.frame_of``): a scale in to_world does
    not distort the distribution, as for ``photometric_area``. Editable and
    differentiable through ``mi.traverse`` (``to_world``): moving or aiming the
    luminaire needs no reload and no recompilation.

Units: intensity in candela; a diffuse surface of albedo ρ then has radiance
ρE/π in cd/m² with E in lux.
"""

import math

import drjit as dr
import mitsuba as mi

from .luminaires import SharedLuminaire, color_norm, intensity_key, luminous_opening, prepare_pose_gradients
from .plugin import direction_sample, surface_interaction, variant_class
from .properties import checked_emission, constant_texture, number, plugin_error, reconstruction_settings
from .sampling.directions import shifted
from .sampling.frames import frame_of, from_frame, to_frame
from .sampling.opening_surface import OpeningSurface

PLUGIN = "photometric_point"
PARAMETERS = ("filename", "intensity", "raw_intensity", "scale", "tilt_deg", "levels", "tolerance", "mode", "method",
              "resolution", "opening", "opening_width", "opening_length", "opening_height", "near_field", "near_field_ratio",
              "to_world")          # what the docstring lists (the CLI suggests from these)


class PhotometricPoint(SharedLuminaire):
    def __init__(self, props):
        mi.Emitter.__init__(self, props)
        self.m_flags = mi.EmitterFlags.DeltaPosition
        self.intensity = constant_texture(self, PLUGIN, props, "intensity")
        self.set_scale(PLUGIN, props)
        self.filename = props.get("filename", "")
        self.luminaire = self.load_file(props, reconstruction_settings(props, PLUGIN)) \
            if self.filename else None
        self.raw_intensity = bool(props.get("raw_intensity", False))
        self.color_norm = color_norm(self, intensity_key(props))
        self.opening = luminous_opening(props, PLUGIN, self.luminaire)
        self.surface = None
        if bool(props.get("near_field", False)):
            if self.opening is None:
                raise plugin_error(PLUGIN, "near_field", "needs an opening (the file's, or one given with 'opening')")
            self.surface = OpeningSurface(self.opening)
            self.near_distance = number(props, PLUGIN, "near_field_ratio", 5.0, float, 0.0) * self.surface.size
        self.to_world = (getattr(mi, "AffineTransform4f", None) or mi.Transform4f)(self.world_transform())
        self._update_frame()
        self._make_constants()

    def _update_frame(self):
        """Position and world → luminaire rows from ``to_world``, once per change (not per
        sample), opaque so a new pose is new data for the same kernels."""
        dr.make_opaque(self.to_world)
        self.position, self.rows = frame_of(self.to_world)
        dr.make_opaque(self.position, *self.rows)
        self.pose_grad = dr.grad_enabled(self.position, *self.rows)
        self._short_for = None
        self.canonical = None
        if self.luminaire is not None:
            # The short light sample's one rotation (no derivative: it is not used with one): a
            # receiver → light direction to the solid's canonical frame, light → receiver.
            f, rows = self.luminaire.model.frame, [dr.detach(r) for r in self.rows]
            self.canonical = mi.Frame3f(*[sum(rows[k] * -float(f[k][j]) for k in range(3)) for j in range(3)])
            dr.make_opaque(self.canonical.s, self.canonical.t, self.canonical.n)

    def _local(self, w):
        """Luminaire-frame direction of a world direction (unit when w is)."""
        return to_frame(self.rows, w)

    # -- what photometric_direct walks (its public interface) ---------------
    walk_kind = "point"

    def walk_position(self):
        """The luminaire's position (Dr.Jit, differentiable in to_world)."""
        return self.position

    def walk_near(self, si):
        """Lanes of ``si`` in the near field (``near_field``; False everywhere without it)."""
        if self.surface is None:
            return mi.Bool(False)
        return dr.squared_norm(mi.Vector3f(self.position - si.p)) < self.near_distance ** 2

    def walk_opening(self, si, brdf, active, count=256):
        """The opening's light at ``si`` unoccluded, Σ brdf · L(ω) · ΔA cos⁺ · cos_r / r² over a
        fixed quadrature of about ``count`` points (``OpeningSurface.quadrature``), in one
        symbolic loop; ``brdf(w, active)`` the receiver's BSDF toward w."""
        if not hasattr(self, "_quadrature"):
            points, normals, weights = self.surface.quadrature(count)
            f = lambda x: mi.Float(x.astype("float32"))                                 # noqa: E731
            self._quadrature = [mi.Vector3f(f(a[:, 0]), f(a[:, 1]), f(a[:, 2])) for a in (points, normals)]
            self._quadrature += [f(weights), len(weights)]
        points, normals, weights, count = self._quadrature
        colour = self._spectrum(surface_interaction(si.wavelengths), active)

        def body(q, total):
            local = dr.gather(mi.Vector3f, points, q, active)
            y = self._position() + from_frame(self.rows, local)
            v = mi.Vector3f(si.p - y)
            r2 = dr.squared_norm(v)
            w = v * dr.rsqrt(dr.maximum(r2, 1e-30))
            lw = self._local(w)
            cos_y = self.surface.facing(dr.gather(mi.Vector3f, normals, q, active), lw)
            cos_r = -dr.dot(si.n, w)
            on = active & (cos_r > 0) & (cos_y > 0) & (r2 > 0)
            lum = colour * self._candela(lw) / self.surface.projected_area(lw)
            weight = dr.gather(mi.Float, weights, q, active)
            value = brdf(-w, on) * lum * (weight * cos_y * cos_r / dr.maximum(r2, 1e-30))
            return q + 1, total + dr.select(on, value, 0.0)
        _, total = dr.while_loop(state=(mi.UInt32(0), dr.zeros(mi.Spectrum, dr.width(si.p))),
                                 cond=lambda q, _: q < count, body=body, label="opening")
        return total

    # -- helpers -----------------------------------------------------------
    def _position(self):
        return self.position

    def _candela(self, local_dir):
        """Candela towards a unit local direction (1 for the isotropic point)."""
        if self.luminaire is None:
            return mi.Float(1.0)
        return self.solid.evaluate(local_dir)

    def _spectrum(self, si, active):
        return self.intensity.eval(si, active) * (self.scale * self.color_norm)

    def colour(self, wavelengths, active=True):
        """What multiplies the file's candela (colour, ``scale``), per channel or wavelength:
        with ``solid``, the intensity an opening's luminance and a glare calculation use."""
        return self._spectrum(surface_interaction(wavelengths), active)

    # -- sampling ------------------------------------------------------------
    # A member of a photometric_array is never sampled by the scene (the array answers for
    # it), but Dr.Jit traces every live emitter into every emitter call of every render: its
    # Mitsuba-facing methods then record nothing (measured: 256 members traced in full added
    # ~0.15 s to each render). The walks photometric_direct takes call ``walk_eval``.
    in_array = False

    def sample_direction(self, it, sample, active=True):
        if self.in_array:
            return dr.zeros(mi.DirectionSample3f), mi.Spectrum(0.0)
        if self._short_form():
            return self._sample_short(it, active)
        p = self._position()
        d = mi.Vector3f(p - it.p)
        dist = dr.norm(d)
        inv_dist = dr.rcp(dist)
        # At the light itself there is no direction: any unit vector, with zero weight.
        ds = direction_sample(self, it, p, mi.Vector3f(0.0), mi.Point2f(0.0),
                              dr.select(dist > 0, d * inv_dist, mi.Vector3f(0.0, 0.0, 1.0)), dist, 1.0, True)
        if self.surface is not None:
            near = active & (dist < self.near_distance)
            y, n, code = self._opening_point(sample, near)
            to_y = mi.Vector3f(y - it.p)
            r = dr.norm(to_y)
            near_ds = direction_sample(self, it, y, n, code, to_y / dr.maximum(r, 1e-30), r, 1.0, True)
            ds = dr.select(near, near_ds, ds)
        return ds, self.walk_eval(it, ds, active)

    def _short_form(self):
        """Whether ``sample_direction`` may take its short form: no near field, no derivative
        with respect to the pose (whose receiver-cosine factor ``walk_eval`` adds; a pose's
        gradients reach the emitter through ``parameters_changed``, which sets ``pose_grad``),
        and the isotropic point or a solid with an octahedral table (asked once per luminaire:
        a fit may still be running when the emitter is built)."""
        if self.surface is not None or self.pose_grad:
            return False
        if self.luminaire is None:
            return True
        if self._short_for is not self.luminaire:
            self._short_for, self._short_ok = self.luminaire, getattr(self.solid, "octahedral", None) is not None
        return self._short_ok

    def _sample_short(self, it, active):
        """The light sample of ``sample_direction`` in the fewest traced operations. Dr.Jit
        records every live emitter's code into every render (twice under Mitsuba's ``path``,
        whose loop is recorded twice), so at 256 separate points each recorded operation costs
        about half a millisecond a render: whole-vector operations, one rotation into the
        solid's canonical frame (``canonical``), one spectrum multiplication, the record's
        constants made once (``_make_constants``); the value of ``walk_eval`` to rounding."""
        si, zero_n, zero_uv, one, true, pointer = self._constants
        d = mi.Vector3f(self.position - it.p)                 # receiver → light
        dist2 = dr.dot(d, d)
        inv = dr.rsqrt(dr.maximum(dist2, 1e-30))             # at the light: no direction, no light
        k = inv * inv * self.scale
        if self.luminaire is not None:
            k *= self.solid.canonical_lookup(self.canonical.to_local(d), inv)
        k = dr.select(active & (dist2 > 0), k, 0.0)
        if si is None:
            si = surface_interaction(it.wavelengths)
        value = self.intensity.eval(si, active) * (k if self.color_norm == 1.0 else k * self.color_norm)
        ds = mi.DirectionSample3f(self.position, zero_n, zero_uv, it.time, one, true, d * inv, dist2 * inv, pointer)
        return ds, value

    def _make_constants(self):
        """What every short-form record holds, made once (literals, nothing evaluated): the
        interaction a constant colour is evaluated at (None in spectral variants, where the
        wavelengths vary), zero normal and uv, pdf 1, delta true, the emitter pointer."""
        si = None if mi.is_spectral else dr.zeros(mi.SurfaceInteraction3f)
        self._constants = (si, mi.Normal3f(0.0), mi.Point2f(0.0), mi.Float(1.0), mi.Bool(True), mi.EmitterPtr(self))

    def _opening_point(self, sample, active):
        """A world point on the opening for uniforms ``sample``: (point, normal, its code)."""
        local, n, code = self.surface.sample(mi.Point2f(sample), active)
        return self._position() + from_frame(self.rows, local), from_frame(self.rows, n), code

    def _near_value(self, it, code, active):
        """What the opening point of ``code`` sends to ``it``: L(ω) A cos⁺ / r² (see
        ``sampling.opening_surface``), from the luminaire's own pose (so its gradient flows)."""
        local, n = self.surface.point(code, active)
        y = self._position() + from_frame(self.rows, local)
        v = mi.Vector3f(it.p - y)
        r2 = dr.squared_norm(v)
        w = v * dr.rsqrt(dr.maximum(r2, 1e-30))
        lw = self._local(w)
        cos = self.surface.facing(n, lw)
        luminance = self._spectrum(surface_interaction(it.wavelengths), active) * self._candela(lw) \
            / self.surface.projected_area(lw)
        return dr.select(active & (r2 > 0), luminance * (self.surface.area * cos / dr.maximum(r2, 1e-30)), 0.0)

    def pdf_direction(self, it, ds, active=True):
        return mi.Float(0.0)

    def eval_direction(self, it, ds, active=True):
        if self.in_array:
            return mi.Spectrum(0.0)
        return self.walk_eval(it, ds, active)

    def walk_eval(self, it, ds, active=True):
        """Illuminance-giving intensity/d² arriving at `it` from the light (0 at d = 0); in the
        near field (``near_field``), what the opening point ``ds`` holds sends there.
        The geometry is the light's own position (ds.p is that point): integrators such as
        prb pass a detached ds, and the gradient with respect to where the light is and how
        it is aimed must still flow.

        Mitsuba's prb also evaluates the receiver's BSDF with that detached direction, so
        the receiver cosine would carry no derivative with respect to the light's position.
        The value is multiplied by cos(n, ω)/cos(n, ds.d) with ω from the light's own
        position: exactly 1, and its derivative is that cosine's where ds.d is detached
        (exact for diffuse receivers) and zero where ds.d is differentiable (no double count,
        as in photometric_direct)."""
        d = mi.Vector3f(self._position() - it.p)
        dist2 = dr.squared_norm(d)
        inv_dist = dr.rsqrt(dr.maximum(dist2, 1e-30))
        w = d * inv_dist
        local = self._local(-w)
        value = self._spectrum(surface_interaction(it.wavelengths), active) * self._candela(local) * inv_dist * inv_dist
        if dr.grad_enabled(self.position, *self.rows):     # (1 in value: only its derivative counts)
            n = mi.Vector3f(it.n)
            cos_given = dr.dot(n, ds.d)
            cos_own = dr.dot(n, w)
            value *= dr.select(dr.abs(cos_given) > 1e-6, cos_own / cos_given, 1.0)
        value = dr.select(active & (dist2 > 0), value, 0.0)
        if self.surface is not None:
            near = active & (dist2 < self.near_distance ** 2)
            value = dr.select(near, self._near_value(it, ds.uv, near), value)
        return value

    def sample_ray(self, time, wavelength_sample, spatial_sample, direction_sample, active=True):
        if self.in_array:
            return dr.zeros(mi.Ray3f), mi.Spectrum(0.0)
        si = dr.zeros(mi.SurfaceInteraction3f)
        wavelengths, weight = self.intensity.sample_spectrum(si, shifted(wavelength_sample), active)
        weight = weight * (self.scale * self.color_norm)
        if self.luminaire is None:
            local = mi.warp.square_to_uniform_sphere(direction_sample)
            inv_pdf = mi.Float(4.0 * math.pi)
            candela = mi.Float(1.0)
        else:
            local, pdf = self.sampler.sample(direction_sample)
            candela = self._candela(local)
            inv_pdf = dr.select(pdf > 0, dr.rcp(pdf), 0.0)
        d = dr.normalize(from_frame(self.rows, local))
        origin = self._position()
        if self.surface is not None:
            # from the opening: a point by area, weighted A cos⁺ / A_proj (1 on average over the
            # opening: its luminance is uniform)
            on, n, _ = self.surface.sample(mi.Point2f(spatial_sample), active)
            origin = origin + from_frame(self.rows, on)
            weight = weight * (self.surface.area * self.surface.facing(n, local) / self.surface.projected_area(local))
        ray = mi.Ray3f(origin, d, time, wavelengths)
        return ray, dr.select(active, weight * candela * inv_pdf, 0.0)

    def sample_position(self, time, sample, active=True):
        ps = dr.zeros(mi.PositionSample3f)
        ps.p = self._position()
        ps.n = mi.Normal3f(0.0)
        ps.uv = mi.Point2f(0.5)
        ps.time = time
        ps.pdf = mi.Float(1.0)
        ps.delta = mi.Bool(True)
        return ps, mi.Float(1.0)

    def pdf_position(self, ps, active=True):
        return mi.Float(0.0)

    def eval(self, si, active=True):
        return mi.Spectrum(0.0)

    def sample_wavelengths(self, si, sample, active=True):
        """Wavelengths and the intensity towards world-space ``si.wi`` (ptracer's
        connection to the sensor); isotropic weight where ``si.wi`` is zero."""
        wavelengths, weight = self.intensity.sample_spectrum(si, shifted(sample), active)
        if self.in_array:
            return wavelengths, weight * 0.0
        if self.luminaire is not None:
            norm2 = dr.squared_norm(si.wi)
            candela = self._candela(self._local(si.wi))
            weight = weight * dr.select(norm2 > 0, candela, 1.0)
        return wavelengths, weight * (self.scale * self.color_norm)

    def bbox(self):
        p = [float(dr.detach(c)[0]) for c in (self.position.x, self.position.y, self.position.z)]
        return mi.ScalarBoundingBox3f(mi.ScalarPoint3f(*p))

    # -- parameters ----------------------------------------------------------
    def traverse(self, callback):
        mi.Emitter.traverse(self, callback)
        callback.put("scale", self.scale, mi.ParamFlags.Differentiable)
        callback.put("intensity", self.intensity, mi.ParamFlags.Differentiable)
        callback.put("to_world", self.to_world, mi.ParamFlags.Differentiable)
        self.put_filename(callback)

    def parameters_changed(self, keys):
        self.checked_scale(PLUGIN, keys)
        checked_emission(self, PLUGIN, keys, "intensity")
        self.reload_file(PLUGIN, keys)
        self.color_norm = color_norm(self)
        if not keys or "to_world" in keys or "filename" in keys:
            self._update_frame()
            if self.luminaire is not None and dr.grad_enabled(self.to_world.matrix):
                prepare_pose_gradients([self.solid])
        dr.make_opaque(self.scale)
        mi.Emitter.parameters_changed(self, keys)

    def to_string(self):
        source = self.filename or "isotropic"
        mode = getattr(self.solid, "mode", "-")
        return f"PhotometricPoint[filename=\"{source}\", mode={mode}, scale={self.scale}]"


def define():
    """``PhotometricPoint`` as a Mitsuba emitter of the current variant."""
    return variant_class(mi.Emitter, PhotometricPoint)
