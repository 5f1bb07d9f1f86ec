"""``photometric_direct``: noise-free direct light from photometric emitters.

At every shading point the light of each ``photometric_point`` and ``photometric_area`` is
computed deterministically: a point with one shadow ray; an area source by visiting every
leaf of its bintree (``emitters.subdivision``) in depth-first order, each leaf contributing
L(ω) · f(ω) · P, with P the leaf's exact projected solid angle (Lambert's polygon formula,
clipped to the receiver's horizon) and L, f at the leaf's direction. Visibility is tested at
each leaf's four corners and centre; where the five rays disagree the leaf is refined further
(``occlusion_depth`` quadtree levels), and the unresolved remainder contributes the visible
fraction its rays estimate, looked up along the mean of its unoccluded directions.

Parameters
----------
threshold_sr : float, default 0.005
    Leaf solid angle (with the size rule: smaller than distance / ``point_ratio``).
max_depth : int, default 18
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
max_path_depth : int, default 4
    ``max_depth`` of the nested path integrator.
hide_emitters : bool, default false
    Leave out emitters seen directly by the camera (as Mitsuba's integrators do).

Other emitters (Mitsuba's own) get one light sample per shading point; emitters seen
directly by the camera are included. Lanes whose receiver faces away from a source cast no
ray for it; leaves whose five rays agree are not refined; a far source is one leaf.
"""

import math

import numpy as np

import photometry


def define(mi, dr):
    from .subdivision import PlanarSource, disk_coverage, projected_solid_angle

    def check(settings):
        PlanarSource.check_settings(settings["threshold_sr"], settings["max_depth"], settings["point_ratio"])
        if not 0 <= settings["occlusion_depth"] <= 6:
            raise photometry.PhotometryError(f"occlusion_depth must be in 0..6, got {settings['occlusion_depth']}")
        if settings["max_depth"] + 2 * settings["occlusion_depth"] > 31:
            raise photometry.PhotometryError("max_depth + 2 occlusion_depth must not exceed 31 (one bit a level)")
        if settings["leaf"] not in ("polygon", "point"):
            raise photometry.PhotometryError(f"leaf must be 'polygon' or 'point', got {settings['leaf']!r}")

    def is_ours(emitter, name):
        return type(emitter).__name__ == name

    class PhotometricDirect(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.settings = {"threshold_sr": float(props.get("threshold_sr", 0.005)),
                             "max_depth": int(props.get("max_depth", 18)),
                             "point_ratio": float(props.get("point_ratio", 5.0)),
                             "occlusion_depth": int(props.get("occlusion_depth", 5)),
                             "leaf": str(props.get("leaf", "polygon"))}
            check(self.settings)
            self.indirect = bool(props.get("indirect", False))
            self.hide_emitters = bool(props.get("hide_emitters", False))
            self.nested = None
            if self.indirect:
                self.nested = mi.load_dict({"type": "path", "max_depth": int(props.get("max_path_depth", 4)),
                                            "hide_emitters": True})

        # -- per emitter ---------------------------------------------------------
        def _point(self, scene, em, si, brdf, active):
            p = em._position()
            d = mi.Vector3f(p - si.p)
            dist = dr.norm(d)
            w = d / dist
            ds = dr.zeros(mi.DirectionSample3f)
            ds.p, ds.d, ds.dist = p, w, dist
            facing = active & (dr.dot(si.n, w) > 0) & (dist > 0)
            visible = facing & ~scene.ray_test(si.spawn_ray_to(p), facing)
            cos = dr.dot(si.n, w)
            return dr.select(visible, brdf(w, facing) * em.eval_direction(si, ds, visible) * cos, 0.0)

        def _area(self, scene, em, si, brdf, active):
            geo = em._geo()
            src = PlanarSource(geo.o, geo.U, geo.V, geo.n, disk=geo.disk, threshold_sr=self.settings["threshold_sr"],
                               max_depth=self.settings["max_depth"], point_ratio=self.settings["point_ratio"])
            occ_levels = 2 * self.settings["occlusion_depth"]
            leaf_mode = self.settings["leaf"]
            r = si.p
            n = mi.Vector3f(si.n)
            rel = src._vec(src.o) - mi.Vector3f(r)
            h = src.height(r)
            U, V = src._vec(src.U), src._vec(src.V)
            src_n = src._vec(src.n)
            corners = [rel, rel + U, rel + U + V, rel + V]
            sees = mi.Bool(False)
            for c in corners:
                sees |= dr.dot(n, c) > 0
            go = mi.Bool(active) & (h > 0) & sees          # facing away: no ray, no leaf
            lenU, lenV = float(np.linalg.norm(src.U)), float(np.linalg.norm(src.V))
            zero = mi.Float(0.0)

            def leaf_value(u0, u1, v0, v1, vis_frac, w_mean, use_mean):
                q = [rel + U * a + V * b for a, b in ((u0, v0), (u1, v0), (u1, v1), (u0, v1))]
                center = rel + U * (0.5 * (u0 + u1)) + V * (0.5 * (v0 + v1))
                w = dr.normalize(dr.select(use_mean, w_mean, center))
                cos_s = -dr.dot(w, src_n)
                if leaf_mode == "polygon":
                    geometric = projected_solid_angle(n, q)
                else:
                    d2 = dr.squared_norm(center)
                    geometric = (u1 - u0) * (v1 - v0) * src.N * dr.maximum(cos_s, 0.0) \
                        * dr.maximum(dr.dot(n, w), 0.0) / d2
                if src.disk:
                    geometric *= disk_coverage(u0, u1, v0, v1)
                sp = dr.zeros(mi.SurfaceInteraction3f)
                sp.wavelengths = si.wavelengths
                radiance = em._radiance(sp, -w, cos_s, mi.Bool(True))
                return brdf(w, mi.Bool(True)) * radiance * (geometric * vis_frac)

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
                center = rel + U * (0.5 * (u0 + u1)) + V * (0.5 * (v0 + v1))
                omega = src._solid_angle(rel, U, V, u0, u1, v0, v1, h)
                leaf = src.is_leaf(rel, h, omega, u0, u1, v0, v1, depth)
                q = [rel + U * a + V * b for a, b in ((u0, v0), (u1, v0), (u1, v1), (u0, v1))]
                above = mi.Bool(False)
                for c in q:
                    above |= dr.dot(n, c) > 0
                if src.disk:
                    cover, _ = src._coverage(u0, u1, v0, v1)
                    above &= cover > 0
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
                along_u = (u1 - u0) * lenU >= (v1 - v0) * lenV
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

            one = mi.Float(1.0)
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
            for em in scene.emitters():
                if is_ours(em, "PhotometricArea"):
                    result += self._area(scene, em, si, brdf, active)
                elif is_ours(em, "PhotometricPoint"):
                    result += self._point(scene, em, si, brdf, active)
                elif sampler is not None:
                    result += self._other(scene, em, si, brdf, sampler, active)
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
            return (f"PhotometricDirect[threshold_sr={s['threshold_sr']}, max_depth={s['max_depth']}, "
                    f"occlusion_depth={s['occlusion_depth']}, leaf={s['leaf']}, indirect={self.indirect}]")

    return PhotometricDirect
