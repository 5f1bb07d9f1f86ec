"""``photometric_array``: many point luminaires as one Mitsuba emitter, the luminaire of each light
sample chosen by importance: from distributions cached per region of the scene (the default), or
through a light tree.

Mitsuba picks one emitter per light sample uniformly (or by ``sampling_weight``), whatever the
shading point: under 48 luminaires a desk mostly samples luminaires across the room that add
nothing. An array holds its luminaires as members and picks one per light sample by its
contribution at the shading point. The ``grid`` selection (``emitters.sampling.lightgrid``)
caches, per cell of a grid around the members and per receiver-normal bucket, how much each
member can give there (its file's candela, distance, receiver cosine), at first use; a sample
reads the cell's distribution through an alias table and splits its ``leading`` members by
their exact unoccluded illuminance at the receiver: a few gathers, whatever N. The ``tree``
descends a light tree (``emitters.sampling.lighttree``): O(log N) nodes per sample, each
bounding its luminaires' positions, nadir directions, emission cones and peak intensities, then
the exact choice in a leaf. Either way the chosen member's contribution is divided by its exact
probability (unbiased: every member that can light a point keeps a non-zero probability), which
is also reported as the sample's ``pdf`` so ``prb`` scales its gradients alike. Light tracing
picks members in proportion to their flux.

The members' poses, dimming and colours are stored as Dr.Jit arrays (rebuilt when a member is
edited) and read by index, so a render traces one member evaluation per distinct file and
colour, not one per luminaire: the traced code and the per-sample cost do not grow with N (the
members themselves record nothing into renders: see ``photometric_point.in_array``).

Parameters
----------
nested ``photometric_point`` emitters
    The members, each with its own file, scale, intensity and to_world. XML:
    ``<emitter type="photometric_array"><emitter type="photometric_point" id="a">…</emitter>…``;
    dict: ``{"type": "photometric_array", "a": {"type": "photometric_point", …}, …}``. Edited
    through ``mi.traverse`` under the array's name (``lamps.a.to_world``, ``lamps.a.scale``);
    their scale and pose stay differentiable.
selection : string, default "grid"
    ``"grid"`` (above); ``"tree"`` (above); ``"exact"``: pᵢ ∝ Yᵢ Iᵢ(ωᵢ)/dᵢ² · (max(n·ωᵢ, 0) + 0.05),
    the unoccluded illuminance of every member at the shading point (the best choice without
    visibility, at O(N) per sample); ``"uniform"``: 1/N (for comparison).
leading : integer, default 2
    For the grid: how many of each cell's leading members are chosen among by the exact weight
    above at the receiver (0 … 16; 0: the cached distribution alone, the cheapest).
cluster : integer, default 16
    Members per light-tree leaf; the tree picks a leaf, then one of its members by the exact
    weight above (1 … 64).

``photometric_direct`` sums every member, as it does separate luminaires.
"""

import drjit as dr
import mitsuba as mi
import numpy as np

from photometry.solid import stack_octahedral

from .luminaires import prepare_pose_gradients, texture_luminance
from .plugin import direction_sample, surface_interaction, variant_class
from .properties import choice, plugin_error, texture_arrays
from .sampling.directions import shifted
from .sampling.frames import from_frame, to_frame
from .sampling import lightgrid
from .sampling.lightgrid import LightGrid
from .sampling.lighttree import EPSILON_COS, LightTree, build, profile

PLUGIN = "photometric_array"
PARAMETERS = ("selection", "cluster", "leading")          # what the docstring lists (the CLI suggests from these)


_PROFILES = {}                     # id(solid) → (solid, its γ profile), once per file and process

def solid_profile(solid):
    if solid is None:
        return profile(None)
    if id(solid) not in _PROFILES:
        _PROFILES[id(solid)] = (solid, profile(solid))
    return _PROFILES[id(solid)][1]

def texture_signature(texture):
    """What tells two constant emission textures apart: their class and parameter values."""
    values = []
    for key, value in mi.traverse(texture).items():
        values.append((key, tuple(np.round(np.array(dr.detach(value), dtype=np.float64).ravel(), 7))))
    return type(texture).__name__, texture.class_name(), tuple(sorted(values))

def concat(values):
    """One array of the members' values: differentiable (dr.concat) where one carries a
    gradient, else copied through the host, as dr.concat of N arrays compiles a kernel of N
    scatters (11 s for 64 members, minutes for 256)."""
    if len(values) == 1:
        return values[0]
    if any(dr.grad_enabled(v) for v in values):
        return dr.concat(values)
    return type(values[0])(np.concatenate([np.array(v, dtype=np.float32).ravel() for v in values]))


def _select(mask, a, b):
    # RGB variants' wavelengths are an empty Color0f, which select does not take
    return a if dr.size_v(a) == 0 else dr.select(mask, a, b)


class PhotometricArray:
    def __init__(self, props):
        mi.Emitter.__init__(self, props)
        self.m_flags = mi.EmitterFlags.DeltaPosition
        self.selection = choice(props, PLUGIN, "selection", ("grid", "tree", "exact", "uniform"), "grid")
        self.cluster = props.get("cluster", 16)
        self.leading = props.get("leading", 2)
        if not (isinstance(self.leading, int) and 0 <= self.leading <= 16):
            raise plugin_error(PLUGIN, "leading", f"must be an integer in 0..16, got {self.leading!r}")
        if not (isinstance(self.cluster, int) and 1 <= self.cluster <= 64):
            raise plugin_error(PLUGIN, "cluster", f"must be an integer in 1..64, got {self.cluster!r}")
        self.members, self.names = [], []
        for key in props.keys():
            value = props.get(key)
            if isinstance(value, mi.Object) and not isinstance(value, mi.Emitter):
                raise plugin_error(PLUGIN, key, "must be a photometric_point emitter")
            if isinstance(value, mi.Emitter):
                if getattr(value, "walk_kind", None) != "point":
                    raise plugin_error(PLUGIN, key, "must be a photometric_point emitter "
                                                    f"(got {type(value).__name__})")
                if getattr(value, "surface", None) is not None:
                    raise plugin_error(PLUGIN, key, "near_field is not supported for a member: make it a "
                                                    "separate photometric_point")
                value.in_array = True             # (see photometric_point.in_array)
                self.members.append(value)
                # XML children are named by their id (the parser names them _arg_N)
                self.names.append(value.id() if value.id() and key.startswith("_") else key)
        if not self.members:
            raise plugin_error(PLUGIN, "members", "needs at least one nested photometric_point emitter")
        self._build()

    # -- the members as Dr.Jit arrays ---------------------------------------------------
    def _build(self):
        """Positions, frames, dimming and kind (file and colour) of every member as Dr.Jit
        arrays read by index (differentiable in the members' scale and pose). What needs the
        members' solids (flux distribution, light tree, stacked texture) is made at first use:
        while a scene loads, a solid may still be being fitted on another loader thread, and
        nothing may wait for it then (see ``luminaires.Luminaire``)."""
        ems = self.members
        self.position = mi.Point3f(*[concat([em.position[c] for em in ems]) for c in range(3)])
        self.rows = tuple(mi.Vector3f(*[concat([em.rows[r][c] for em in ems]) for c in range(3)])
                          for r in range(3))
        self.factor = concat([mi.Float(em.scale * em.color_norm) for em in ems])
        keys, self.kinds, kind_of = {}, [], []
        for em in ems:
            key = (id(em.luminaire) if em.luminaire is not None else None, texture_signature(em.intensity))
            if key not in keys:
                keys[key] = len(self.kinds)
                self.kinds.append(em)             # a representative: its solid, sampler, texture
            kind_of.append(keys[key])
        self.kind_of = np.array(kind_of, dtype=np.uint32)
        self.kind = mi.UInt32(self.kind_of)
        self.luminance = np.array([self._luminance(em) for em in ems])
        self.luma = mi.Float(self.luminance.astype(np.float32))
        dr.make_opaque(self.position, *self.rows, self.factor, self.kind, self.luma)
        self.prepared = False

    def _prepare(self):
        """The parts made from the members' solids, at first use (all host data: this may run
        while Mitsuba records its symbolic calls)."""
        if self.prepared:
            return
        ems = self.members
        self._stack_kinds()
        flux = self.fluxes()
        self.flux_distribution = mi.DiscreteDistribution(
            mi.Float((flux if flux.sum() > 0 else np.ones(len(ems))).astype(np.float32)))
        self.tree = self.grid = None
        if self.selection in ("tree", "grid"):
            # Read from the members (evaluated), not from self.position: this may run inside
            # Mitsuba's symbolic call, where the concatenated arrays cannot be read back.
            pos = np.array([[float(dr.detach(em.position[c])[0]) for c in range(3)] for em in ems])
            rows = np.array([[[float(dr.detach(em.rows[r][c])[0]) for c in range(3)] for r in range(3)] for em in ems])
            if self.selection == "tree":
                self.tree = LightTree(build(pos, rows[:, 2], self.luminance,
                                            [solid_profile(em.solid) for em in ems], cluster=self.cluster))
            else:
                self.tables = [lightgrid.ISOTROPIC if em.luminaire is None else lightgrid.candela_table(em.solid)
                               for em in self.kinds]
                self.grid_candela = lightgrid.CandelaTables(self.tables)
                self.grid = LightGrid(lightgrid.build(pos, rows, self.luminance, self._candela_numpy,
                                                      leading=self.leading))
        self.prepared = True

    def _candela_numpy(self, x, y, z):
        """Candela of every member toward its local directions (arrays (P, N)), from each
        file's ``candela_table`` (the grid's weights)."""
        out = np.empty(x.shape, dtype=np.float32)
        for k, table in enumerate(self.tables):
            mine = self.kind_of == k
            out[:, mine] = lightgrid.table_lookup(table, x[:, mine], y[:, mine], z[:, mine])
        return out

    def _luminance(self, em):
        """Y of a member's colour × scale × colour norm (candela per unit candela of its file)."""
        factor = float(np.array(dr.detach(em.scale * em.color_norm)).ravel()[0])
        return max(texture_luminance(em.intensity) * factor, 0.0)

    def fluxes(self):
        """Lumens of each member (numpy), for light tracing's choice."""
        out = [(4.0 * np.pi if em.luminaire is None else em.solid.flux()) * y
               for em, y in zip(self.members, self.luminance)]
        return np.maximum(np.array(out, dtype=np.float64), 0.0)

    def _by_kind(self, index, active, value):
        """``value(member, on)`` of the kind of each lane's member (one evaluation per file
        and colour, selected per lane)."""
        if len(self.kinds) == 1:
            return value(self.kinds[0], active)
        kind = dr.gather(mi.UInt32, self.kind, index, active)
        out = None
        for k, em in enumerate(self.kinds):
            on = active & (kind == k)
            v = value(em, on)
            out = v if out is None else tuple(_select(on, a, b) for a, b in zip(v, out))
        return out

    def _stack_kinds(self):
        """Several files: their octahedral tables stacked in one texture (one lookup per
        evaluation, not one per file), where they have one and it fits."""
        self.stack = None
        if len(self.kinds) > 1:
            self.stack = stack_octahedral([em.solid if em.luminaire is not None else None for em in self.kinds])

    @staticmethod
    def _candela(em, local):
        return mi.Float(1.0) if em.luminaire is None else em.solid.evaluate(local)

    def _candela_of(self, index, local, active):
        """Candela of member ``index`` toward its local direction ``local``."""
        if len(self.kinds) == 1:
            return self._candela(self.kinds[0], local)
        kind = dr.gather(mi.UInt32, self.kind, index, active)
        if self.stack is not None:
            return self.stack.evaluate_drjit(local, kind, active)
        value = mi.Float(0.0)
        for k, em in enumerate(self.kinds):
            value = dr.select(kind == k, self._candela(em, local), value)
        return value

    def _emission(self, it, index, given_d, active):
        """Member ``index``'s position, unit direction to it, squared distance and what it
        gives at ``it`` (as its own eval_direction: Y·I/d², with the cosine ratio that keeps
        prb's position gradients, when the direction ``given_d`` is not ours)."""
        p = dr.gather(mi.Point3f, self.position, index, active)
        rows = [dr.gather(mi.Vector3f, r, index, active) for r in self.rows]
        d = mi.Vector3f(p - it.p)
        dist2 = dr.squared_norm(d)
        inv_dist = dr.rsqrt(dr.maximum(dist2, 1e-30))
        w = d * inv_dist
        local = to_frame(rows, -w)
        si = surface_interaction(it.wavelengths)
        spectrum, = self._by_kind(index, active, lambda em, on: (em.intensity.eval(si, on),))
        candela = self._candela_of(index, local, active)
        factor = dr.gather(mi.Float, self.factor, index, active)
        value = spectrum * (factor * candela * inv_dist * inv_dist)
        if given_d is not None:
            n = mi.Vector3f(it.n)
            cos_given = dr.dot(n, given_d)
            value *= dr.select(dr.abs(cos_given) > 1e-6, dr.dot(n, w) / cos_given, 1.0)
        return p, w, dist2, dr.select(active & (dist2 > 0), value, 0.0)

    # -- what photometric_direct walks -------------------------------------------------
    walk_kind = "array"

    def walk_members(self):
        return list(self.members)

    def walk_count(self):
        return len(self.members)

    def walk_differentiable(self):
        """Whether a member's pose, scale or colour carries a gradient (then photometric_direct
        walks the members one by one, each differentiable through its own parameters)."""
        return dr.grad_enabled(self.position, *self.rows, self.factor) or any(
            dr.grad_enabled(v) for em in self.members for v in texture_arrays(em.intensity))

    def walk_member(self, it, index, active=True):
        """Member ``index``'s position, unit direction to it from ``it``, squared distance and
        the illuminance-giving Y·I/d² it sends there (one lookup for every member)."""
        self._prepare()
        return self._emission(it, index, None, active)

    # -- selection -------------------------------------------------------------------
    def _weight(self, it, index, active, tabulated=False):
        """A member's exact selection weight at ``it``: the luminance it gives there
        (Y·I/d²) × (the receiver cosine + ε); with ``tabulated``, I from the grid's tables."""
        d = dr.detach(mi.Vector3f(dr.gather(mi.Point3f, self.position, index, active) - it.p))
        rows = [dr.detach(dr.gather(mi.Vector3f, r, index, active)) for r in self.rows]
        dist2 = dr.squared_norm(d)
        inv_dist = dr.rsqrt(dr.maximum(dist2, 1e-30))
        w = d * inv_dist
        local = to_frame(rows, -w)
        if tabulated:
            layer = dr.gather(mi.UInt32, self.kind, index, active) if len(self.kinds) > 1 else None
            candela = self.grid_candela.evaluate(local, layer, active)
        else:
            candela = self._candela_of(index, local, active)
        n = mi.Vector3f(it.n)
        cos = dr.select(dr.squared_norm(n) > 0, dr.maximum(dr.dot(n, w), 0.0) + EPSILON_COS, 1.0)
        value = dr.gather(mi.Float, self.luma, index, active) * candela * inv_dist * inv_dist * cos
        return dr.select(active & (dist2 > 0), value, 0.0)

    def _choose(self, it, sample, active):
        """A member for each lane, its probability and, where known, its emission."""
        self._prepare()
        n_members = len(self.members)
        if self.selection == "uniform":
            return mi.UInt32(dr.minimum(sample.x * n_members, n_members - 1)), mi.Float(1.0 / n_members), None
        if self.selection == "exact":
            index, prob, _ = LightTree.stream_pick(lambda i: self._weight(it, i, active), mi.UInt32(n_members),
                                                   lambda j: j, sample.x, active)
            return index, prob, None
        if self.selection == "grid":
            index, prob, _ = self.grid.sample(it.p, it.n, sample.x, lambda i: self._weight(it, i, active, True),
                                              active)
            return index, prob, None
        # The tree uses sample.x, the choice inside its leaf sample.y (fresh bits).
        node, _, prob = self.tree.sample(it.p, it.n, sample.x, active)
        count = dr.gather(mi.UInt32, self.tree.count, node, active)
        first = dr.gather(mi.UInt32, self.tree.first, node, active)
        index, share, _ = LightTree.stream_pick(lambda i: self._weight(it, i, active), count,
                                                lambda j: dr.gather(mi.UInt32, self.tree.order, first + j, active),
                                                sample.y, active)
        return index, prob * share, None

    def selection_pdfs(self, it, active=True):
        """Probability of each member at ``it`` (a list of Dr.Jit floats)."""
        self._prepare()
        n_members = len(self.members)
        if self.selection == "uniform":
            return [mi.Float(1.0 / n_members)] * n_members
        if self.selection == "exact":
            weights = [self._weight(it, mi.UInt32(i), active) for i in range(n_members)]
            total = sum(weights[1:], weights[0])
            return [k * dr.select(total > 0, dr.rcp(total), 0.0) for k in weights]
        if self.selection == "grid":
            return [self.grid.pdf(it.p, it.n, mi.UInt32(i), lambda j: self._weight(it, j, active, True), active)
                    for i in range(n_members)]
        out = [None] * n_members
        tree = self.tree.numpy
        for node, prob in self.tree.leaf_probabilities(it.p, it.n).items():
            members = tree["order"][tree["first"][node]:tree["first"][node] + tree["count"][node]]
            weights = [self._weight(it, mi.UInt32(int(i)), active) for i in members]
            total = sum(weights[1:], weights[0])
            for i, k in zip(members, weights):
                out[int(i)] = prob * dr.select(total > 0, k / dr.maximum(total, 1e-38), 1.0 / len(members))
        return out

    # -- direct sampling -------------------------------------------------------------
    def sample_direction(self, it, sample, active=True):
        index, prob, emission = self._choose(it, sample, active)
        p, w, dist2, value = emission if emission is not None else self._emission(it, index, None, active)
        dist = dr.sqrt(dist2)
        ds = direction_sample(self, it, p, mi.Vector3f(0.0), mi.Point2f(mi.Float(index), 0.0),
                              dr.select(dist > 0, w, mi.Vector3f(0.0, 0.0, 1.0)), dist,
                              dr.select(prob > 0, prob, 1.0), True)
        ok = active & (prob > 0) & (dist > 0)
        return ds, dr.select(ok, value * dr.rcp(ds.pdf), 0.0)

    def _member_index(self, ds):
        return mi.UInt32(dr.clip(ds.uv.x + 0.5, 0.0, len(self.members) - 0.5))

    def eval_direction(self, it, ds, active=True):
        """The contribution of the member a direction sample chose (``ds.uv.x``), without
        its selection probability (as a single luminaire's)."""
        self._prepare()
        return self._emission(it, self._member_index(ds), ds.d, active)[3]

    def pdf_direction(self, it, ds, active=True):
        return mi.Float(0.0)

    # -- emission sampling (light tracing) -----------------------------------------------
    def _pick_by_flux(self, u, active):
        """A member ∝ flux for uniforms u: index, probability, rescaled u."""
        self._prepare()
        index, u, pmf = self.flux_distribution.sample_reuse_pmf(u, active)
        return index, pmf, u

    def sample_ray(self, time, wavelength_sample, spatial_sample, direction_sample, active=True):
        index, pmf, _ = self._pick_by_flux(spatial_sample.x, active)
        si = dr.zeros(mi.SurfaceInteraction3f)

        def emit(em, on):
            wavelengths, weight = em.intensity.sample_spectrum(si, shifted(wavelength_sample), on)
            if em.luminaire is None:
                return wavelengths, weight * (4.0 * np.pi), mi.warp.square_to_uniform_sphere(direction_sample)
            local, pdf = em.sampler.sample(direction_sample)
            inv_pdf = dr.select(pdf > 0, dr.rcp(pdf), 0.0)
            return wavelengths, weight * (em.solid.evaluate(local) * inv_pdf), local
        wavelengths, weight, local = self._by_kind(index, active, emit)
        rows = [dr.gather(mi.Vector3f, r, index, active) for r in self.rows]
        d = dr.normalize(from_frame(rows, local))
        ray = mi.Ray3f(dr.gather(mi.Point3f, self.position, index, active), d, time, wavelengths)
        factor = dr.gather(mi.Float, self.factor, index, active)
        return ray, dr.select(active & (pmf > 0), weight * (factor / dr.maximum(pmf, 1e-38)), 0.0)

    def sample_position(self, time, sample, active=True):
        index, pmf, _ = self._pick_by_flux(sample.x, active)
        ps = dr.zeros(mi.PositionSample3f)
        ps.p = dr.gather(mi.Point3f, self.position, index, active)
        ps.n = mi.Normal3f(0.0)
        ps.uv = mi.Point2f(mi.Float(index), 0.0)
        ps.time = time
        ps.pdf = pmf
        ps.delta = mi.Bool(True)
        return ps, dr.select(pmf > 0, dr.rcp(pmf), 0.0)

    def pdf_position(self, ps, active=True):
        return mi.Float(0.0)

    def eval(self, si, active=True):
        return mi.Spectrum(0.0)

    def sample_wavelengths(self, si, sample, active=True):
        """Wavelengths and the intensity towards ``si.wi`` of the member at ``si.p`` (light
        tracing's connection from a member's position to the sensor): the nearest member."""
        self._prepare()
        best, index = None, mi.UInt32(0)
        for i in range(len(self.members)):
            p = dr.gather(mi.Point3f, self.position, mi.UInt32(i))
            d2 = dr.squared_norm(mi.Vector3f(p - si.p))
            if best is None:
                best = d2
            else:
                closer = d2 < best
                best = dr.select(closer, d2, best)
                index = dr.select(closer, mi.UInt32(i), index)
        rows = [dr.gather(mi.Vector3f, r, index, active) for r in self.rows]
        candela = self._candela_of(index, to_frame(rows, si.wi), active)
        wavelengths, weight = self._by_kind(index, active,
                                            lambda em, on: em.intensity.sample_spectrum(si, shifted(sample), on))
        factor = dr.gather(mi.Float, self.factor, index, active)
        return wavelengths, weight * factor * dr.select(dr.squared_norm(si.wi) > 0, candela, 1.0)

    def bbox(self):
        box = mi.ScalarBoundingBox3f()
        for em in self.members:
            box.expand(em.bbox())
        return box

    # -- parameters --------------------------------------------------------------------
    def traverse(self, callback):
        mi.Emitter.traverse(self, callback)
        for name, em in zip(self.names, self.members):
            callback.put(name, em, mi.ParamFlags.Differentiable)

    def parameters_changed(self, keys):
        self._build()
        if any(dr.grad_enabled(em.to_world.matrix) for em in self.members):
            self._prepare()
            prepare_pose_gradients([self.stack] if self.stack is not None else
                                   [em.solid for em in self.kinds if em.luminaire is not None])
        mi.Emitter.parameters_changed(self, keys)

    def to_string(self):
        return f"PhotometricArray[members={len(self.members)}, kinds={len(self.kinds)}, selection={self.selection}]"


def define():
    """``PhotometricArray`` as a Mitsuba emitter of the current variant."""
    return variant_class(mi.Emitter, PhotometricArray)
