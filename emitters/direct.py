"""``photometric_direct``: noise-free direct light from photometric emitters.

At every shading point the light of each ``photometric_point``, ``photometric_area`` and
``photometric_cylinder`` is computed deterministically: a point with one shadow ray; an area
source by visiting every leaf of its bintree (``emitters.sampling.planar``) in depth-first order,
each leaf contributing L(ω) · f(ω) · P, with P the leaf's exact projected solid angle
(Lambert's polygon formula, clipped to the receiver's horizon) and L, f at the leaf's
direction; a tube by the same walk over the band of it the receiver sees (P of each leaf's
chord rectangle, always the true tube whatever the emitter's ``mode``) and its caps as disks. Visibility is tested at
each leaf's four corners and centre; where the five rays disagree the leaf is refined further
(``occlusion_depth`` quadtree levels), and the unresolved remainder contributes the visible
fraction its rays estimate, looked up along the mean of its unoccluded directions.

Parameters
----------
threshold_sr : float, default 0.005
    Leaf solid angle (with the size rule: smaller than distance / ``point_ratio``).
subdivision_depth : int, default 18
    Deepest bintree level of the geometric subdivision.
point_ratio : float, default 5
    Size rule; a source farther than this many sizes is one leaf (no subdivision).
occlusion_depth : int, default 5
    Quadtree levels of occlusion refinement (each two bintree levels); with 0 a leaf whose
    five rays disagree keeps the visible fraction of them.
leaf : string, default "polygon"
    ``"polygon"``: each leaf's exact projected solid angle (exact for a Lambertian source);
    ``"point"``: the published element-as-point-source, I(ω)·ΔA/A·cos α/d².
indirect : bool, default false
    Add indirect light: a BSDF-sampled ray continued by a nested ``path`` integrator that
    hides the emission it first hits (so direct light is never counted twice).
max_depth : int, default 4
    Path length with ``indirect`` (as for every Mitsuba integrator; ``max_path_depth``, its old
    name, is deprecated). Before this release ``max_depth`` was the subdivision depth.
hide_emitters : bool, default false
    Leave out emitters seen directly by the camera (as Mitsuba's integrators do).

Other emitters (Mitsuba's own) get one light sample per shading point; emitters seen
directly by the camera are included. Lanes whose receiver faces away from a source cast no
ray for it; leaves whose five rays agree are not refined; a far source is one leaf.
"""

import drjit as dr
import mitsuba as mi

import photometry

from .plugin import variant_class
from .properties import choice, number, renamed, subdivision_settings, texture_arrays
from .sampling.planar import PlanarLeaves, PlanarSource
from .sampling.tube import TubeLeaves


PLUGIN = "photometric_direct"
PARAMETERS = ("threshold_sr", "subdivision_depth", "point_ratio", "occlusion_depth", "leaf", "indirect", "max_depth",
              "hide_emitters", "max_path_depth")          # what the docstring lists (the CLI suggests from these)
GATHER_POINTS = 8           # from this many separate point luminaires on, they are walked in one loop


def check_settings(settings):
    """What the single parameters' checks cannot see: the walk keeps its path as bits."""
    if settings["max_depth"] + 2 * settings["occlusion_depth"] > 31:
        raise photometry.PhotometryError(f"{PLUGIN}: parameters 'subdivision_depth' + 2 'occlusion_depth' must "
                                         "not exceed 31 (one bit a level)")

def point_differentiable(em):
    return dr.grad_enabled(em.position, *em.rows, em.scale) or any(
        dr.grad_enabled(v) for v in texture_arrays(em.intensity))


class PhotometricDirect:
    def __init__(self, props):
        mi.SamplingIntegrator.__init__(self, props)
        self.settings = subdivision_settings(props, PLUGIN, threshold_sr=0.005, depth=18)
        self.settings["occlusion_depth"] = number(props, PLUGIN, "occlusion_depth", 5, int, 0, 6)
        self.settings["leaf"] = choice(props, PLUGIN, "leaf", ("polygon", "point"), "polygon")
        check_settings(self.settings)
        self.indirect = bool(props.get("indirect", False))
        self.hide_emitters = bool(props.get("hide_emitters", False))
        self.nested = None
        if self.indirect:
            old = renamed(props, PLUGIN, "max_path_depth", "max_depth")
            depth = number({"max_depth": old} if old is not None else props, PLUGIN, "max_depth", 4, int, -1)
            self.nested = mi.load_dict({"type": "path", "max_depth": depth,
                                        "hide_emitters": True})

    # -- per emitter ---------------------------------------------------------
    def _point(self, scene, em, si, brdf, active):
        p = em.walk_position()
        d = mi.Vector3f(p - si.p)
        dist = dr.norm(d)
        w = d / dist
        ds = dr.zeros(mi.DirectionSample3f)
        ds.p, ds.d, ds.dist = p, w, dist
        cos = dr.dot(si.n, w)
        if getattr(em, "surface", None) is None:
            facing = active & (cos > 0) & (dist > 0)
            visible = facing & ~scene.ray_test(si.spawn_ray_to(p), facing)
            return dr.select(visible, brdf(w, facing) * em.walk_eval(si, ds, visible) * cos, 0.0)
        # near_field: within its five-times distance the opening lights the receiver, seen as
        # its centre is (the one shadow ray each lane traces; the centre itself may lie behind
        # the receiver's plane, so near lanes test it whatever the cosine)
        near = active & em.walk_near(si) & (dist > 0)
        facing = active & ~near & (cos > 0) & (dist > 0)
        clear = ~scene.ray_test(si.spawn_ray_to(p), facing | near)
        visible, seen = facing & clear, near & clear
        far = dr.select(visible, brdf(w, facing) * em.walk_eval(si, ds, visible) * cos, 0.0)
        return far + dr.select(seen, em.walk_opening(si, brdf, seen), 0.0)

    def _array(self, scene, em, si, brdf, active):
        """Every member of a luminaire array: one after the other in a symbolic loop over
        the array's data (one walk in the code, whatever the count), or, where a member's
        parameters carry a gradient, as separate luminaires."""
        if em.walk_differentiable():
            return self._points(scene, em.walk_members(), si, brdf, active)
        count = em.walk_count()

        def body(i, total):
            p, w, dist2, value = em.walk_member(si, i, active)
            cos = dr.dot(si.n, w)
            facing = active & (cos > 0) & (dist2 > 0)
            visible = facing & ~scene.ray_test(si.spawn_ray_to(p), facing)
            return i + 1, total + dr.select(visible, brdf(w, facing) * value * cos, 0.0)
        _, total = dr.while_loop(state=(mi.UInt32(0), dr.zeros(mi.Spectrum, dr.width(si.p))),
                                 cond=lambda i, _: i < count, body=body, label="array")
        return total

    def _points(self, scene, ems, si, brdf, active):
        """Separate point luminaires: each traced on its own when few or differentiable,
        else gathered into one uniform ``photometric_array`` for this call and walked as its
        members in one loop (a render's code then stays the size of one luminaire's,
        where 256 traced walks took LLVM minutes to compile)."""
        total = dr.zeros(mi.Spectrum, dr.width(si.p))
        near = [em for em in ems if getattr(em, "surface", None) is not None]
        for em in near:                           # (an array walks its members as points)
            total += self._point(scene, em, si, brdf, active)
        ems = [em for em in ems if getattr(em, "surface", None) is None]
        if len(ems) < GATHER_POINTS or any(point_differentiable(em) for em in ems):
            for em in ems:
                total += self._point(scene, em, si, brdf, active)
            return total
        names = [em.id() for em in ems]
        gathered = mi.load_dict(dict({"type": "photometric_array", "selection": "uniform"},
                                     **{f"m{i:05d}": em for i, em in enumerate(ems)}))
        for em, name in zip(ems, names):          # Mitsuba's loader renamed them after their keys
            em.set_id(name)
            em.in_array = False                    # (still the scene's own luminaires: see in_array)
        return self._array(scene, gathered, si, brdf, active)

    def _panels(self, scene, em, si, brdf, active):
        """Every panel of a ``photometric_panels`` mesh, one after the other in a symbolic loop
        (one walk in the code, whatever the count)."""
        count = em.walk_count()
        active = mi.Bool(active)

        def body(i, total, *counts):
            src, radiance = em.walk_panel(i, self.settings)
            leaves = PlanarLeaves(src, si, self.settings["leaf"], radiance)
            total = total + self._walk(scene, si, brdf, leaves, leaves.go & active)
            # the walk's counters are the loop's own: carried out of it, not read inside
            return (i + 1, total) + tuple(c + w for c, w in zip(counts, self._stats.pop()))
        zero = mi.UInt32(0)
        _, total, *counts = dr.while_loop(state=(mi.UInt32(0), dr.zeros(mi.Spectrum, dr.width(si.p)), zero, zero,
                                                 zero), cond=lambda i, *_: i < count, body=body, label="panels")
        self._stats.append(tuple(counts))
        return total

    def _source(self, geo):
        """This integrator's bintree over a planar source (its own threshold and depth)."""
        return PlanarSource(geo.o, geo.U, geo.V, geo.n, disk=geo.disk, threshold_sr=self.settings["threshold_sr"],
                            max_depth=self.settings["max_depth"], point_ratio=self.settings["point_ratio"])

    def _area(self, scene, em, si, brdf, active):
        src = self._source(em.walk_geometry())
        adapter = PlanarLeaves(src, si, self.settings["leaf"], em.walk_radiance)
        return self._walk(scene, si, brdf, adapter, adapter.go & mi.Bool(active))

    def _tube(self, scene, em, si, brdf, active):
        tube, caps = em.walk_geometry()
        side = TubeLeaves(tube, self.settings, si, self.settings["leaf"], em.walk_radiance)
        result = self._walk(scene, si, brdf, side, side.go & mi.Bool(active))
        for cap in caps:
            leaves = PlanarLeaves(self._source(cap), si, self.settings["leaf"], em.walk_radiance)
            result += self._walk(scene, si, brdf, leaves, leaves.go & mi.Bool(active))
        return result

    def _walk(self, scene, si, brdf, src, go):
        """Visit every leaf of a source's bintree depth first (the path kept as bits, no
        stack), refining leaves whose five shadow rays disagree."""
        occ_levels = 2 * self.settings["occlusion_depth"]
        r = si.p
        n = mi.Vector3f(si.n)

        def leaf_value(u0, u1, v0, v1, vis_frac, w_mean, use_mean):
            w = dr.normalize(dr.select(use_mean, w_mean, src.center(u0, u1, v0, v1)))
            cos_s = src.cos_source(u0, u1, v0, v1, w)
            sp = dr.zeros(mi.SurfaceInteraction3f)
            sp.wavelengths = si.wavelengths
            radiance = src.radiance(sp, -w, cos_s)
            return brdf(w, mi.Bool(True)) * radiance * (src.geometric(u0, u1, v0, v1, w, cos_s) * vis_frac)

        def visibility(u0, u1, v0, v1, test):
            """Visible count of the leaf's corners and centre, the visible fraction they
            estimate (centre 1/2, corners 1/8 each: 17 % lower RMS than equal weights on
            straight shadow edges across a square, measured) and the sum of the unit
            directions to the visible ones."""
            count = mi.UInt32(0)
            fraction = mi.Float(0.0)
            total = mi.Vector3f(0.0)
            for k, (a, b) in enumerate(((u0, v0), (u1, v0), (u1, v1), (u0, v1), (0.5 * (u0 + u1), 0.5 * (v0 + v1)))):
                p = src.point(a, b)
                ok = test & ~scene.ray_test(si.spawn_ray_to(p), test)
                count += dr.select(ok, 1, 0)
                fraction += dr.select(ok, 0.5 if k == 4 else 0.125, 0.0)
                total += dr.select(ok, dr.normalize(mi.Vector3f(p - r)), 0.0)
            return count, fraction, total

        def cond(go, *_):
            return go

        def body(go, u0, u1, v0, v1, depth, path, axis, occ, occ_count, acc, n_rays, n_leaves, n_refined):
            leaf = src.is_leaf(u0, u1, v0, v1, depth)
            above = mi.Bool(False)
            for c in src.corners(u0, u1, v0, v1):
                above |= dr.dot(n, c) > 0
            above &= src.present(u0, u1, v0, v1)
            test = go & leaf & above
            count, vis, w_sum = visibility(u0, u1, v0, v1, test)
            mixed = (count > 0) & (count < 5)
            refine = test & mixed & (occ_count < occ_levels) & (depth < 31)
            split = go & ((~leaf & above) | refine)
            # -- accumulate a finished leaf ------------------------------------
            done_leaf = test & ~refine & (count > 0)
            contribution = leaf_value(u0, u1, v0, v1, vis, w_sum, mixed)
            acc = acc + dr.select(done_leaf, contribution, 0.0)
            n_rays += dr.select(test, mi.UInt32(5), mi.UInt32(0))
            n_leaves += dr.select(done_leaf, mi.UInt32(1), mi.UInt32(0))
            n_refined += dr.select(refine, mi.UInt32(1), mi.UInt32(0))
            # -- descend to the lower child --------------------------------------
            along_u = src.along_u(u0, u1, v0, v1)
            mid_u, mid_v = 0.5 * (u0 + u1), 0.5 * (v0 + v1)
            is_occ = refine & leaf
            n_u1 = dr.select(split & along_u, mid_u, u1)
            n_v1 = dr.select(split & ~along_u, mid_v, v1)
            n_path = dr.select(split, path << 1, path)
            n_axis = dr.select(split, (axis << 1) | dr.select(along_u, mi.UInt32(1), mi.UInt32(0)), axis)
            n_occ = dr.select(split, (occ << 1) | dr.select(is_occ, mi.UInt32(1), mi.UInt32(0)), occ)
            n_occ_count = dr.select(split & is_occ, occ_count + 1, occ_count)
            n_depth = dr.select(split, depth + 1, depth)
            # -- or move to the next node: up past upper children, then across -----
            advance = go & ~split
            ups = dr.tzcnt(~path)
            finished = advance & (ups >= depth)
            ups = dr.minimum(ups, depth)
            mask = dr.select(ups >= 32, mi.UInt32(0xFFFFFFFF), (mi.UInt32(1) << ups) - 1)
            k_u = dr.popcnt(axis & mask)
            k_v = ups - k_u
            a_u0 = u1 - (u1 - u0) * mi.Float(mi.UInt32(1) << k_u)
            a_v0 = v1 - (v1 - v0) * mi.Float(mi.UInt32(1) << k_v)
            a_occ_count = occ_count - dr.popcnt(occ & mask)
            a_path, a_axis, a_occ = path >> ups, axis >> ups, occ >> ups
            a_depth = depth - ups
            sib_u = (a_axis & 1) == 1
            s_u0 = dr.select(sib_u, u1, a_u0)
            s_u1 = dr.select(sib_u, u1 + (u1 - a_u0), u1)
            s_v0 = dr.select(sib_u, a_v0, v1)
            s_v1 = dr.select(sib_u, v1, v1 + (v1 - a_v0))
            u0 = dr.select(advance, s_u0, u0)
            u1 = dr.select(advance, s_u1, n_u1)
            v0 = dr.select(advance, s_v0, v0)
            v1 = dr.select(advance, s_v1, n_v1)
            path = dr.select(advance, a_path | 1, n_path)
            axis = dr.select(advance, a_axis, n_axis)
            occ = dr.select(advance, a_occ, n_occ)
            occ_count = dr.select(advance, a_occ_count, n_occ_count)
            depth = dr.select(advance, a_depth, n_depth)
            go = go & ~finished
            return go, u0, u1, v0, v1, depth, path, axis, occ, occ_count, acc, n_rays, n_leaves, n_refined

        zero, one = mi.Float(0.0), mi.Float(1.0)
        state = (go, mi.Float(zero), mi.Float(one), mi.Float(zero), mi.Float(one), mi.UInt32(0), mi.UInt32(0),
                 mi.UInt32(0), mi.UInt32(0), mi.UInt32(0), dr.zeros(mi.Spectrum, dr.width(r)),
                 mi.UInt32(0), mi.UInt32(0), mi.UInt32(0))
        state = dr.while_loop(state=state, cond=cond, body=body,
                              labels=("go", "u0", "u1", "v0", "v1", "depth", "path", "axis", "occ",
                                      "occ_count", "acc", "rays", "leaves", "refined"))
        self._stats.append(state[-3:])
        return state[-4]

    def _other(self, scene, em, si, brdf, sampler, active):
        ds, weight = em.sample_direction(si, sampler.next_2d(active), active)
        ok = active & (ds.pdf > 0) & (dr.dot(si.n, ds.d) > 0)
        ok &= ~scene.ray_test(si.spawn_ray_to(ds.p), ok)
        return dr.select(ok, brdf(ds.d, ok) * weight * dr.dot(si.n, ds.d), 0.0)

    # -- the integrator ------------------------------------------------------------
    def direct_light(self, scene, si, brdf, sampler=None, active=True):
        """Σ over emitters of ∫ f(ω) L(ω) cos α dω at ``si``; ``brdf(w_world, active)`` is
        f without the cosine (1 gives illuminance). Other emitters get one light sample
        when a sampler is given, else they are left out."""
        result = dr.zeros(mi.Spectrum, dr.width(si.p))
        self._stats = []
        walks = {"planar": self._area, "tube": self._tube, "array": self._array, "panels": self._panels}
        points = []
        # In the order of the emitters' ids, not the order a parallel load happened to
        # finish them in: the walks are traced one after the other, so the same scene loaded
        # again gives the same kernel (a cache hit) instead of a fresh compilation.
        for em in sorted(scene.emitters(), key=lambda e: e.id()):
            kind = getattr(em, "walk_kind", None)         # this project's luminaires
            if kind == "point":
                points.append(em)
            elif kind in walks:
                result += walks[kind](scene, em, si, brdf, active)
            elif sampler is not None:
                result += self._other(scene, em, si, brdf, sampler, active)
        if points:
            result += self._points(scene, points, si, brdf, active)
        return result

    def sample(self, scene, sampler, ray, medium=None, active=True):
        si = scene.ray_intersect(ray, active)
        valid = si.is_valid()
        result = dr.zeros(mi.Spectrum, dr.width(valid))
        env = scene.environment()
        if env is not None:
            result += dr.select(~valid, env.eval(si, ~valid), 0.0)
        if not self.hide_emitters:
            emitter = si.emitter(scene, valid)
            result += dr.select(valid, emitter.eval(si, valid), 0.0)
        bsdf = si.bsdf(ray)
        ctx = mi.BSDFContext()

        def brdf(w, on):
            wo = si.to_local(w)
            cos = mi.Frame3f.cos_theta(wo)
            value = bsdf.eval(ctx, si, wo, on & valid & (cos > 0))
            return value / dr.maximum(cos, 1e-7)

        result += self.direct_light(scene, si, brdf, sampler, valid)
        if self.indirect:
            bs, bsdf_weight = bsdf.sample(ctx, si, sampler.next_1d(valid), sampler.next_2d(valid), valid)
            more = valid & (bs.pdf > 0)
            nested, _, _ = self.nested.sample(scene, sampler, si.spawn_ray(si.to_world(bs.wo)), medium, more)
            result += dr.select(more, bsdf_weight * nested, 0.0)
        return result, valid, []

    def illuminance(self, scene, si, active=True, stats=False):
        """Illuminance (lux, per channel) on receivers ``si`` (p, n) from every photometric
        emitter, deterministic; other emitters are ignored. With ``stats``, also the
        shadow rays, leaves and occlusion refinements per receiver (summed over area
        sources)."""
        value = self.direct_light(scene, si, lambda w, on: mi.Spectrum(1.0), None, active)
        if not stats:
            return value
        counts = [sum((s[i] for s in self._stats), mi.UInt32(0)) for i in range(3)]
        return value, dict(zip(("rays", "leaves", "refined"), counts))

    def aov_names(self):
        return []

    def to_string(self):
        s = self.settings
        return (f"PhotometricDirect[threshold_sr={s['threshold_sr']}, subdivision_depth={s['max_depth']}, "
                f"occlusion_depth={s['occlusion_depth']}, leaf={s['leaf']}, indirect={self.indirect}]")


def define():
    """``PhotometricDirect`` as a Mitsuba integrator of the current variant."""
    return variant_class(mi.SamplingIntegrator, PhotometricDirect)
