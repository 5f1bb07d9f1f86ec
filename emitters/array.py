"""``photometric_array``: many point luminaires as one Mitsuba emitter, the luminaire of each light
sample chosen by importance.

Mitsuba picks one emitter per light sample uniformly (or by ``sampling_weight``), whatever the
shading point: under 48 luminaires a desk mostly samples luminaires across the room that add
nothing. An array holds its luminaires as members and picks member i with probability

    pᵢ = wᵢ / Σⱼ wⱼ,  wᵢ = Yᵢ Iᵢ(ωᵢ) / dᵢ² · (max(n·ωᵢ, 0) + ε)

at the shading point (Yᵢ the luminance of the member's colour × scale; n the receiver's normal,
ε = 0.05 so lights behind a surface keep a chance, for two-sided and transmitting BSDFs; no
normal, as in a medium: the cosine factor is 1): the unoccluded illuminance each member gives
there. The estimator returns the chosen member's contribution over pᵢ (unbiased for any w > 0
where the member contributes), and reports pᵢ as the sample's ``pdf`` so ``prb`` scales its
gradients alike. Light tracing picks members in proportion to their flux.

Parameters
----------
nested ``photometric_point`` emitters
    The members, each with its own file, scale, intensity and to_world. XML:
    ``<emitter type="photometric_array"><emitter type="photometric_point" id="a">…</emitter>…``;
    dict: ``{"type": "photometric_array", "a": {"type": "photometric_point", …}, …}``. Edited
    through ``mi.traverse`` under the array's name (``lamps.a.to_world``, ``lamps.a.scale``).
selection : string, default "importance"
    ``"importance"`` (above) or ``"uniform"`` (each member 1/N, for comparison).

``photometric_direct`` sums every member, as it does separate luminaires.
"""

import numpy as np

PLUGIN = "photometric_array"
COS_FLOOR = 0.05


def define(mi, dr):
    from .common import LUMA, choice, plugin_error, texture_luminance

    class PhotometricArray(mi.Emitter):
        def __init__(self, props):
            super().__init__(props)
            self.m_flags = mi.EmitterFlags.DeltaPosition
            self.selection = choice(props, PLUGIN, "selection", ("importance", "uniform"), "importance")
            self.members, self.names = [], []
            for key in props.keys():
                value = props.get(key)
                if isinstance(value, mi.Object) and not isinstance(value, mi.Emitter):
                    raise plugin_error(PLUGIN, key, "must be a photometric_point emitter")
                if isinstance(value, mi.Emitter):
                    if getattr(value, "walk_kind", None) != "point":
                        raise plugin_error(PLUGIN, key, "must be a photometric_point emitter "
                                                        f"(got {type(value).__name__})")
                    self.members.append(value)
                    # XML children are named by their id (the parser names them _arg_N)
                    self.names.append(value.id() if value.id() and key.startswith("_") else key)
            if not self.members:
                raise plugin_error(PLUGIN, "members", "needs at least one nested photometric_point emitter")
            self._flux = None

        # -- what photometric_direct walks -------------------------------------------------
        walk_kind = "array"

        def walk_members(self):
            return list(self.members)

        # -- selection -------------------------------------------------------------------
        def _luminance(self, em):
            """Y of a member's colour × scale × colour norm (candela per unit candela of its file)."""
            factor = float(np.array(dr.detach(em.scale * em.color_norm)).ravel()[0])
            return max(texture_luminance(mi, dr, em.intensity) * factor, 0.0)

        def fluxes(self):
            """Lumens of each member (numpy), for light tracing's choice."""
            if self._flux is None:
                out = []
                for em in self.members:
                    lm = 4.0 * np.pi if em.luminaire is None else em.solid.flux()
                    out.append(lm * self._luminance(em))
                self._flux = np.maximum(np.array(out, dtype=np.float64), 0.0)
            return self._flux

        def _contributions(self, it, active):
            """Per member: position, unit direction to it, distance, its spectral contribution
            (what its eval_direction gives) and its selection weight at ``it``."""
            n = mi.Vector3f(it.n)
            has_normal = dr.squared_norm(n) > 0
            out = []
            for em in self.members:
                p = em.walk_position()
                d = mi.Vector3f(p - it.p)
                dist = dr.norm(d)
                w = d * dr.select(dist > 0, dr.rcp(dist), 0.0)
                ds = dr.zeros(mi.DirectionSample3f)
                ds.p, ds.d, ds.dist = p, w, dist
                value = em.eval_direction(it, ds, active)
                if self.selection == "uniform":
                    weight = mi.Float(1.0)
                else:
                    cos = dr.select(has_normal, dr.maximum(dr.dot(n, w), 0.0) + COS_FLOOR, 1.0)
                    weight = dr.detach(_luma(value)) * cos
                out.append((p, w, dist, value, weight))
            return out

        def selection_pdfs(self, it, active=True):
            """Probability of each member at ``it`` (a list of Dr.Jit floats)."""
            parts = self._contributions(it, active)
            total = sum((c[4] for c in parts), mi.Float(0.0))
            inv = dr.select(total > 0, dr.rcp(total), 0.0)
            return [c[4] * inv for c in parts]

        def sample_direction(self, it, sample, active=True):
            parts = self._contributions(it, active)
            total = sum((c[4] for c in parts), mi.Float(0.0))
            target = sample.x * total
            cum = mi.Float(0.0)
            found = mi.Bool(False)
            last = len(parts) - 1
            p, w, dist, value = parts[last][:4]
            weight, index = parts[last][4], mi.UInt32(last)
            for i, (pi, wi, di, vi, ki) in enumerate(parts[:-1]):
                cum += ki
                hit = ~found & (target < cum) & (ki > 0)
                p = dr.select(hit, pi, p)
                w = dr.select(hit, wi, w)
                dist = dr.select(hit, di, dist)
                value = dr.select(hit, vi, value)
                weight = dr.select(hit, ki, weight)
                index = dr.select(hit, mi.UInt32(i), index)
                found |= hit
            pdf = dr.select(total > 0, weight / total, 0.0)
            ds = dr.zeros(mi.DirectionSample3f)
            ds.p, ds.d, ds.dist = p, dr.select(dist > 0, w, mi.Vector3f(0.0, 0.0, 1.0)), dist
            ds.n = mi.Normal3f(0.0)
            ds.uv = mi.Point2f(mi.Float(index), 0.0)
            ds.time = it.time
            ds.pdf = dr.select(pdf > 0, pdf, 1.0)
            ds.delta = mi.Bool(True)
            ds.emitter = mi.EmitterPtr(self)
            ok = active & (pdf > 0) & (dist > 0)
            return ds, dr.select(ok, value * dr.rcp(ds.pdf), 0.0)

        def _member_index(self, ds):
            return mi.UInt32(dr.clip(ds.uv.x + 0.5, 0.0, len(self.members) - 0.5))

        def eval_direction(self, it, ds, active=True):
            """The contribution of the member a direction sample chose (``ds.uv.x``), without
            its selection probability (as a single luminaire's)."""
            index = self._member_index(ds)
            result = dr.zeros(mi.Spectrum, dr.width(it.p))
            for i, em in enumerate(self.members):
                on = active & (index == i)
                result = dr.select(on, em.eval_direction(it, ds, on), result)
            return result

        def pdf_direction(self, it, ds, active=True):
            return mi.Float(0.0)

        def _pick_by_flux(self, u):
            """A member index ∝ flux for a uniform u, its probability and the rescaled u."""
            flux = self.fluxes()
            total = float(flux.sum())
            cdf = np.cumsum(flux) / total if total > 0 else np.linspace(1.0 / len(flux), 1.0, len(flux))
            prob = np.diff(np.concatenate([[0.0], cdf]))
            index = mi.UInt32(len(flux) - 1)
            found = mi.Bool(False)
            for i in range(len(flux) - 1):
                hit = ~found & (u < float(cdf[i]))
                index = dr.select(hit, mi.UInt32(i), index)
                found |= hit
            p = dr.gather(mi.Float, mi.Float(prob), index)
            lo = dr.gather(mi.Float, mi.Float(np.concatenate([[0.0], cdf[:-1]])), index)
            return index, p, dr.clip((u - lo) * dr.select(p > 0, dr.rcp(p), 0.0), 0.0, 1.0 - 1e-7)

        def sample_ray(self, time, wavelength_sample, spatial_sample, direction_sample, active=True):
            index, p, u = self._pick_by_flux(spatial_sample.x)
            ray, weight = None, None
            for i, em in enumerate(self.members):
                on = active & (index == i)
                r, wt = em.sample_ray(time, wavelength_sample, mi.Point2f(u, spatial_sample.y), direction_sample, on)
                ray = r if ray is None else dr.select(on, r, ray)
                weight = wt if weight is None else dr.select(on, wt, weight)
            return ray, dr.select(active & (p > 0), weight * dr.select(p > 0, dr.rcp(p), 0.0), 0.0)

        def sample_position(self, time, sample, active=True):
            index, p, _ = self._pick_by_flux(sample.x)
            ps = dr.zeros(mi.PositionSample3f)
            for i, em in enumerate(self.members):
                ps.p = dr.select(index == i, em.walk_position(), ps.p)
            ps.n = mi.Normal3f(0.0)
            ps.uv = mi.Point2f(mi.Float(index), 0.0)
            ps.time = time
            ps.pdf = p
            ps.delta = mi.Bool(True)
            return ps, dr.select(p > 0, dr.rcp(p), 0.0)

        def pdf_position(self, ps, active=True):
            return mi.Float(0.0)

        def eval(self, si, active=True):
            return mi.Spectrum(0.0)

        def sample_wavelengths(self, si, sample, active=True):
            """Wavelengths and the intensity towards ``si.wi`` of the member at ``si.p`` (light
            tracing's connection from a member's position to the sensor)."""
            best, wavelengths, weight = None, None, None
            for em in self.members:
                d2 = dr.squared_norm(mi.Vector3f(em.walk_position() - si.p))
                wl, wt = em.sample_wavelengths(si, sample, active)
                if best is None:
                    best, wavelengths, weight = d2, wl, wt
                else:
                    closer = d2 < best
                    best = dr.select(closer, d2, best)
                    if mi.is_spectral:
                        wavelengths = dr.select(closer, wl, wavelengths)
                    weight = dr.select(closer, wt, weight)
            return wavelengths, weight

        def bbox(self):
            box = mi.ScalarBoundingBox3f()
            for em in self.members:
                box.expand(em.bbox())
            return box

        # -- parameters --------------------------------------------------------------------
        def traverse(self, callback):
            super().traverse(callback)
            for name, em in zip(self.names, self.members):
                callback.put(name, em, mi.ParamFlags.Differentiable)

        def parameters_changed(self, keys):
            self._flux = None
            super().parameters_changed(keys)

        def to_string(self):
            return f"PhotometricArray[members={len(self.members)}, selection={self.selection}]"

    def _luma(value):
        if mi.is_rgb:
            return value[0] * float(LUMA[0]) + value[1] * float(LUMA[1]) + value[2] * float(LUMA[2])
        return dr.mean(value) if dr.size_v(value) > 1 else value[0]

    return PhotometricArray
