"""``photometric_panels``: many rectangular luminaires of one file as one mesh and one emitter.

An office ceiling of 200 troffers as 200 ``photometric_area`` emitters is 200 Python emitters,
each traced on every render. Here the troffers are the quads of one mesh carrying one emitter:
the render traces one emitter whatever the count, each lane reading its luminaire's corners from
the mesh, and the luminaire of each light sample is chosen by importance (the cached grid or
the light tree of ``photometric_array``) or uniformly. Each luminaire then is a ``photometric_area`` rectangle:
the same solid-angle bintree, the same radiance, the same frame.

The mesh (``panels_mesh`` in Python, ``write_panels_ply`` for XML) holds luminaire i as vertices
4i … 4i+3 = o, o+U, o+U+V, o+V (a Mitsuba ``rectangle``'s corners (−1,−1), (1,−1), (1,1), (−1,1)
under its to_world), faces 2i and 2i+1, texture coordinates (2i + s, t) for (s, t) ∈ [0, 1]²:
a point that Mitsuba hands back without its face (MIS's direction samples carry only p and uv)
names its luminaire by ⌊u/2⌋. The emitter checks this layout at first use.

Parameters
----------
filename : string, optional
    IES LM-63 or EULUMDAT file shared by every panel. Without it the panels are Lambertian.
radiance, intensity, scale, grazing_cos, threshold_sr, subdivision_depth, split, point_ratio,
tilt_deg, levels, tolerance, mode, method, resolution
    As for ``photometric_area``.
dimming : string, optional
    One non-negative factor per panel ("1 0.5 …"); ``mi.traverse`` exposes it as a Float array
    of the panel count (differentiable), the panels' corners as the mesh's ``vertex_positions``.
selection : string, default "grid"
    ``"grid"``: distributions over the panels cached per cell of a grid around them and per
    receiver-normal bucket (``emitters.sampling.lightgrid``), read through an alias table;
    ``"tree"``: a light tree over the panels' centres, nadir directions and profiles, then one
    panel of the leaf by its unoccluded illuminance estimate; ``"uniform"``: 1/N, as Mitsuba picks
    its emitters. The probabilities are exact either way, so MIS and every integrator stay unbiased.
leading : integer, default 0
    For the grid: how many of each cell's leading panels are chosen among by their exact
    unoccluded illuminance at the receiver (0 … 16). Each costs a weight at every light sample
    and at every MIS evaluation; measured, the cached distribution alone gives panels as low a
    noise at equal time (docs/benchmarks.md).
cluster : integer, default 8
    Panels per light-tree leaf (1 … 64).
sampling_weight : float, default 1
    Mitsuba's share of the mesh among the scene's emitters; the panel count weighs it as that many
    separate emitters would be (Mitsuba picks an emitter before this one picks its panel).

Frame: each panel's nadir is its normal (U × V), C = 0° along U, C = 90° along −V (as
``photometric_area`` on a rectangle with the same to_world).
"""

import types

import drjit as dr
import mitsuba as mi
import numpy as np

import photometry

from .luminaires import texture_luminance
from .plugin import direction_sample, surface_interaction, variant_class
from .properties import choice, plugin_error, subdivision_settings
from .sampling.frames import to_frame
from .sampling import lightgrid
from .sampling.lightgrid import LightGrid
from .sampling.lighttree import EPSILON_COS, LightTree, build, profile
from .sampling.planar import PlanarSource, bintree_settings
from .surface import Patch, SurfaceEmitter

PLUGIN = "photometric_panels"
PARAMETERS = ("filename", "radiance", "intensity", "raw_intensity", "scale", "grazing_cos", "threshold_sr",
              "subdivision_depth", "split", "point_ratio", "tilt_deg", "levels", "tolerance", "mode", "method",
              "resolution", "dimming", "selection", "cluster", "leading", "sampling_weight")          # what the docstring lists (the CLI suggests from these)
CORNERS = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])


def panel_arrays(to_worlds):
    """Vertices (4N × 3), faces (2N × 3) and texture coordinates (4N × 2) of N rectangles given
    by their 4 × 4 to_world matrices (numpy)."""
    m = np.asarray(to_worlds, dtype=np.float64).reshape(-1, 4, 4)
    if not len(m):
        raise photometry.PhotometryError(f"{PLUGIN}: needs at least one panel")
    vertices = np.einsum("nij,kj->nki", m[:, :3, :3], CORNERS) + m[:, None, :3, 3]
    base = 4 * np.arange(len(m))[:, None]
    faces = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]], axis=1).reshape(-1, 3)
    st = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    uv = st[None] + np.stack([2.0 * np.arange(len(m)), np.zeros(len(m))], axis=1)[:, None]
    return vertices.reshape(-1, 3), faces.astype(np.uint32), uv.reshape(-1, 2)


def panels_mesh(mi, to_worlds, emitter=None, bsdf=None, name="panels"):
    """A Mitsuba mesh of N rectangles (``to_worlds``), carrying ``emitter`` (a dict or a loaded
    ``photometric_panels``) and ``bsdf``; put it in a scene dict as any shape."""
    import mitsuba as mi_
    vertices, faces, uv = panel_arrays(to_worlds)
    props = mi.Properties()
    if emitter is not None:
        props["emitter"] = mi_.load_dict(emitter) if isinstance(emitter, dict) else emitter
    if bsdf is not None:
        props["bsdf"] = mi_.load_dict(bsdf) if isinstance(bsdf, dict) else bsdf
    mesh = mi.Mesh(name, len(vertices), len(faces), props, has_vertex_normals=False, has_vertex_texcoords=True)
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(vertices.astype(np.float32).ravel())
    params["faces"] = mi.UInt32(faces.ravel())
    params["vertex_texcoords"] = mi.Float(uv.astype(np.float32).ravel())
    params.update()
    return mesh


def write_panels_ply(path, to_worlds):
    """The panels' mesh as a binary PLY (positions, texture coordinates, faces) for
    ``<shape type="ply">`` with a nested ``photometric_panels``."""
    vertices, faces, uv = panel_arrays(to_worlds)
    header = ("ply\nformat binary_little_endian 1.0\n"
              f"element vertex {len(vertices)}\nproperty float x\nproperty float y\nproperty float z\n"
              "property float u\nproperty float v\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    vert = np.concatenate([vertices, uv], axis=1).astype("<f4")
    face = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<i4", 3)])
    face["n"], face["i"] = 3, faces
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(vert.tobytes())
        f.write(face.tobytes())


def check_layout(vertices, faces, uv, where):
    """Refuse a mesh that is not a list of panels in ``panel_arrays``' layout (numpy)."""
    def bad(problem):
        return photometry.PhotometryError(f"{PLUGIN}: the mesh {where} {problem} (make it with "
                                          "emitters.panels.panels_mesh or write_panels_ply)")
    if len(vertices) % 4 or len(vertices) == 0 or len(faces) != len(vertices) // 2:
        raise bad(f"has {len(vertices)} vertices and {len(faces)} faces, not 4 and 2 per panel")
    if uv is None or len(uv) != len(vertices):
        raise bad("has no texture coordinates")
    count = len(vertices) // 4
    _, want_faces, want_uv = panel_arrays(np.tile(np.eye(4), (count, 1, 1)))
    if not np.array_equal(faces, want_faces):
        raise bad("has its faces in another order")
    if np.abs(uv - want_uv).max() > 1e-3:
        raise bad("has other texture coordinates than (2i + s, t) on panel i")
    q = vertices.reshape(-1, 4, 3)
    U, V = q[:, 1] - q[:, 0], q[:, 3] - q[:, 0]
    size = np.maximum(np.linalg.norm(U, axis=1), np.linalg.norm(V, axis=1))
    area = np.linalg.norm(np.cross(U, V), axis=1)
    gap = np.linalg.norm(q[:, 0] + q[:, 2] - q[:, 1] - q[:, 3], axis=1)
    if not np.all(area > 1e-12 * np.maximum(size, 1e-30) ** 2) or not np.all(np.isfinite(area)):
        raise bad(f"has a panel of zero area (panel {int(np.argmin(area))})")
    if np.any(gap > 1e-4 * size):
        raise bad(f"has a panel that is not a parallelogram (panel {int(np.argmax(gap / size))})")
    return count


class MeshBuffers:
    """The arrays a mesh's ``traverse`` hands out, without visiting its BSDF and emitter."""

    def __init__(self, shape):
        mi.TraversalCallback.__init__(self)
        self.shape, self.values = shape, {}

    def put_value(self, name, value, flags, cpptype=None):
        # (C++ hands a pointer and its type, which mi.get_property reads, as mi.traverse does)
        self.values[name] = value if cpptype is None else mi.get_property(value, cpptype, self.shape)

    def put_object(self, name, value, flags):
        pass

    def put(self, name, value, flags, cpptype=None):
        if not isinstance(value, mi.Object):
            self.put_value(name, value, flags, cpptype)


class PhotometricPanels(SurfaceEmitter):
    plugin = PLUGIN

    def __init__(self, props):
        self.settings = subdivision_settings(props, PLUGIN, splits=("midpoint", "solid_angle"))
        self.selection = choice(props, PLUGIN, "selection", ("grid", "tree", "uniform"), "grid")
        self.cluster = props.get("cluster", 8)
        self.leading = props.get("leading", 0)
        if not (isinstance(self.leading, int) and 0 <= self.leading <= 16):
            raise plugin_error(PLUGIN, "leading", f"must be an integer in 0..16, got {self.leading!r}")
        if not (isinstance(self.cluster, int) and 1 <= self.cluster <= 64):
            raise plugin_error(PLUGIN, "cluster", f"must be an integer in 1..64, got {self.cluster!r}")
        self.dimming_text = props.get("dimming", "")
        SurfaceEmitter.__init__(self, props)
        self.dimming = None
        self._brightness()

    def _brightness(self):
        """Y of the colour × scale × colour norm, read here and not at first use (which may
        run inside Mitsuba's symbolic calls, where Dr.Jit results cannot be read back)."""
        factor = float(np.array(dr.detach(self.scale * self.color_norm)).ravel()[0])
        self.brightness = max(texture_luminance(self.emission_texture) * factor, 0.0)
        self.prepared = False

    # -- the mesh ------------------------------------------------------------------------
    def _buffers(self):
        """The mesh's vertex positions, faces and texture coordinates (the arrays it holds,
        so differentiable in its ``vertex_positions``)."""
        shape = self.get_shape()
        if shape is None or not shape.is_mesh():
            kind = "nothing" if shape is None else f"a {shape.class_name().lower()}"
            raise plugin_error(PLUGIN, "shape", f"must be a mesh of panels (the shape it is nested in), not {kind}")
        found = variant_class(mi.TraversalCallback, MeshBuffers)(shape)
        shape.traverse(found)            # (the emitter's get_shape is a Shape: no Mesh methods)
        return shape, found.values

    def _read_mesh(self):
        """The mesh's layout checked, the panel count, and the host copy of its corners."""
        shape, buffers = self._buffers()
        vertices = np.array(buffers["vertex_positions"], dtype=np.float64).reshape(-1, 3)
        faces = np.array(buffers["faces"], dtype=np.int64).reshape(-1, 3)
        uv = np.array(buffers["vertex_texcoords"], dtype=np.float64).reshape(-1, 2)
        self.count = check_layout(vertices, faces, uv if len(uv) else None, f"'{shape.id()}'")
        return vertices.reshape(-1, 4, 3)

    def _dimming(self, count):
        """The dimming array: as set through ``mi.traverse``, else from the ``dimming`` string."""
        if self.dimming is not None:
            if dr.width(self.dimming) != count:
                raise plugin_error(PLUGIN, "dimming", f"must have {count} values (one per panel), "
                                                      f"got {dr.width(self.dimming)}")
            return
        # (all ones where the string is refused, so that mi.traverse offers the array to set right)
        self.dimming = mi.Float(np.ones(count, dtype=np.float32))
        dr.make_opaque(self.dimming)
        if self.dimming_text:
            try:
                values = np.array([float(x) for x in str(self.dimming_text).replace(",", " ").split()])
            except ValueError:
                raise plugin_error(PLUGIN, "dimming", f"must be numbers, got {self.dimming_text!r}") from None
            if len(values) != count:
                raise plugin_error(PLUGIN, "dimming", f"must be {count} numbers (one per panel), got {len(values)}")
            self.dimming = mi.Float(values.astype(np.float32))
            dr.make_opaque(self.dimming)

    def _prepare(self):
        """What depends on the mesh as a whole, at first use (host data only: this may run
        while Mitsuba records its symbolic calls): layout check, dimming, light tree, flux."""
        if not self.prepared:
            self.first_use(self._read, self._stand_in)
            self.prepared = True

    def _stand_in(self):
        """One dark panel, when the mesh is not one of panels (see ``SurfaceEmitter.first_use``)."""
        self.stand_in = {"vertex_positions": mi.Float(CORNERS.astype(np.float32).ravel()), "dimming": mi.Float(0.0)}
        self.count, self.tree, self.grid = 1, None, None
        self.flux_distribution = mi.DiscreteDistribution(mi.Float(1.0))

    def _read(self):
        quads = self._read_mesh()
        self.quads = quads                         # host copy of the corners (glare rows read it)
        self._dimming(self.count)
        dim = np.array(dr.detach(self.dimming), dtype=np.float64)
        if not np.all(dim >= 0):
            raise plugin_error(PLUGIN, "dimming", f"must not be negative (panel {int(np.argmin(dim))}: "
                                                  f"{dim.min():g})")
        U, V = quads[:, 1] - quads[:, 0], quads[:, 3] - quads[:, 0]
        cross = np.cross(U, V)
        area = np.linalg.norm(cross, axis=1)
        luminance = self.brightness * dim
        if self.luminaire is None:
            luminance = luminance * area           # Lambertian: candela toward nadir = L·A
        self.luma = mi.Float(luminance.astype(np.float32))
        flux = luminance if luminance.sum() > 0 else np.ones(self.count)
        self.flux_distribution = mi.DiscreteDistribution(mi.Float(flux.astype(np.float32)))
        self.tree = self.grid = None
        centers, rows = quads.mean(axis=1), self._rows_numpy(U, cross / area[:, None])
        floors = 0.25 * np.einsum("nk,nk->n", U + V, U + V)
        f = lambda x: mi.Float(np.asarray(x, dtype=np.float32))          # noqa: E731
        self.centers = mi.Point3f(*[f(centers[:, k]) for k in range(3)])
        self.frames = [mi.Vector3f(*[f(rows[:, r, k]) for k in range(3)]) for r in range(3)]
        self.floors = f(floors)
        if self.selection == "grid" and self.count > 1:
            self.table = lightgrid.tabulate_function(self._candela_numpy) if self.luminaire is None else \
                lightgrid.candela_table(self.solid)
            self.grid_candela = lightgrid.CandelaTables([self.table])
            self.grid = LightGrid(lightgrid.build(centers, rows, luminance, self._candela_numpy, floors,
                                                  leading=self.leading))
        if self.selection == "tree" and self.count > 1:
            centers = quads.mean(axis=1)
            axes = cross / area[:, None]
            shape = profile(self.solid) if self.luminaire is not None else np.maximum(
                np.cos(np.radians(np.arange(0.0, 180.01, 1.0))), 0.0)
            arrays = build(centers, axes, luminance, [shape] * self.count, cluster=self.cluster)
            self.tree = LightTree(arrays)
            rank = np.empty(self.count, dtype=np.uint32)
            rank[arrays["order"]] = np.arange(self.count, dtype=np.uint32)
            leaf = np.zeros(self.count, dtype=np.uint32)
            for path in arrays["leaves"]:
                node = path[-1]
                leaf[arrays["order"][arrays["first"][node]:arrays["first"][node] + arrays["count"][node]]] = node
            self.rank, self.leaf = mi.UInt32(rank), mi.UInt32(leaf)

    @staticmethod
    def _rows_numpy(U, n):
        """The panels' luminaire frames (N, 3, 3) as ``_frame`` makes them (numpy)."""
        x = U - np.einsum("nk,nk->n", U, n)[:, None] * n
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        return np.stack([x, np.cross(n, x), n], axis=1)

    def _candela_numpy(self, x, y, z):
        """The grid's candela toward local directions (arrays (P, N)): the file's table, or the
        Lambertian weight of ``_weight``."""
        if self.luminaire is None:
            return np.maximum(z, 0.0) + EPSILON_COS
        return lightgrid.table_lookup(self.table, x, y, z)

    def _corners(self, index, active):
        """``corner(k)``: corner k (0 … 3) of each lane's panel."""
        positions = (self.stand_in if self.broken else self._buffers()[1])["vertex_positions"]
        return lambda k: dr.gather(mi.Point3f, positions, 4 * index + k, active)

    def _edges(self, index, active, detached=False):
        """Corner 0 of each lane's panel and its edges U (to corner 1) and V (to corner 3)."""
        corner = self._corners(index, active)
        p0, p1, p3 = corner(0), corner(1), corner(3)
        if detached:
            p0, p1, p3 = dr.detach(p0), dr.detach(p1), dr.detach(p3)
        return p0, mi.Vector3f(p1 - p0), mi.Vector3f(p3 - p0)

    @staticmethod
    def _frame(U, V):
        """|U × V|, and the luminaire frame's rows: X along U, Z the normal U × V."""
        c = dr.cross(U, V)
        N = dr.norm(c)
        n = c * dr.rcp(N)
        x = dr.normalize(U - dr.dot(U, n) * n)
        return N, (x, dr.cross(n, x), n)

    def _panel(self, index, active, settings=None):
        """Panel ``index`` of each lane as a bintree source (this emitter's settings, or the
        ones given) and its luminaire frame (rows), from the mesh's corners (differentiable
        in them)."""
        p0, U, V = self._edges(index, active)
        N, rows = self._frame(U, V)
        inv_N = dr.rcp(N)
        n = rows[2]
        jit = types.SimpleNamespace(o=mi.Vector3f(p0), U=U, V=V, n=n, U_dual=dr.cross(V, n) * inv_N,
                                    V_dual=dr.cross(n, U) * inv_N, N=N, area=N, inv_area=inv_N,
                                    lenU=dr.norm(U), lenV=dr.norm(V))
        settings = settings or self.settings
        return PlanarSource.lanes(jit, **bintree_settings(settings)), rows

    @staticmethod
    def index_of_uv(uv, count):
        return mi.UInt32(dr.clip(dr.floor(0.5 * uv.x), 0.0, count - 1))

    # -- selection ---------------------------------------------------------------------
    def _weight(self, it, index, active, tabulated=False):
        """A panel's selection weight: Y·I/d² toward the receiver × (receiver cosine + ε),
        d from the panel's centre, at least its half diagonal (from the centres, frames and
        floors ``_read`` stores, detached); with ``tabulated``, I from the grid's table."""
        d = mi.Vector3f(dr.gather(mi.Point3f, self.centers, index, active) - it.p)
        d2 = dr.squared_norm(d)
        w = d * dr.rsqrt(dr.maximum(d2, 1e-30))
        n = mi.Vector3f(it.n)
        cos = dr.select(dr.squared_norm(n) > 0, dr.maximum(dr.dot(n, w), 0.0) + EPSILON_COS, 1.0)
        rows = [dr.gather(mi.Vector3f, r, index, active) for r in self.frames]
        if tabulated:
            candela = self.grid_candela.evaluate(to_frame(rows, -w), None, active)
        elif self.luminaire is None:
            candela = dr.maximum(-dr.dot(w, rows[2]), 0.0) + EPSILON_COS
        else:
            candela = self.solid.evaluate(to_frame(rows, -w))
        value = dr.gather(mi.Float, self.luma, index, active) * candela * cos / \
            dr.maximum(d2, dr.gather(mi.Float, self.floors, index, active))
        return dr.select(active, value, 0.0)

    def _choose(self, it, sample, active):
        """A panel per lane, its probability, and two fresh uniforms for its bintree."""
        self._prepare()
        if self.tree is None and self.grid is None:          # uniform (or a single panel)
            x = sample.x * self.count
            index = mi.UInt32(dr.minimum(x, self.count - 1))
            return index, mi.Float(1.0 / self.count), mi.Point2f(dr.clip(x - mi.Float(index), 0.0, 0.99999994),
                                                                   sample.y)
        if self.grid is not None:
            index, prob, x = self.grid.sample(it.p, it.n, sample.x, lambda i: self._weight(it, i, active, True),
                                              active)
            return index, prob, mi.Point2f(x, sample.y)
        node, x, prob = self.tree.sample(it.p, it.n, sample.x, active)
        count = dr.gather(mi.UInt32, self.tree.count, node, active)
        first = dr.gather(mi.UInt32, self.tree.first, node, active)
        index, share, y = LightTree.stream_pick(
            lambda i: self._weight(it, i, active), count,
            lambda j: dr.gather(mi.UInt32, self.tree.order, first + j, active), sample.y, active)
        return index, prob * share, mi.Point2f(x, y)

    def selection_pdf(self, it, index, active=True):
        """Probability that a light sample at ``it`` picks panel ``index``."""
        self._prepare()
        if self.grid is not None:
            return self.grid.pdf(it.p, it.n, index, lambda i: self._weight(it, i, active, True), active)
        if self.tree is None:
            return mi.Float(1.0 / self.count)
        rank = dr.gather(mi.UInt32, self.rank, index, active)
        _, prob = self.tree.pdf(it.p, it.n, rank, active)
        node = dr.gather(mi.UInt32, self.leaf, index, active)
        count = dr.gather(mi.UInt32, self.tree.count, node, active)
        first = dr.gather(mi.UInt32, self.tree.first, node, active)
        share = LightTree.leaf_share(lambda i: self._weight(it, i, active), count,
                                     lambda j: dr.gather(mi.UInt32, self.tree.order, first + j, active),
                                     index, active)
        return prob * share

    # -- emission ------------------------------------------------------------------------
    def _dimmed(self, index, active):
        dimming = self.stand_in["dimming"] if self.broken else self.dimming
        return self.scale * dr.gather(mi.Float, dimming, index, active)

    def _patch_of(self, index, active, settings=None):
        """Panel ``index`` as a bintree source and as the Patch it emits from."""
        src, rows = self._panel(index, active, settings)
        return src, Patch(rows, rows[2], self._dimmed(index, active), src.jit.inv_area)

    def patch(self, si, active, hit=False):
        self._prepare()
        index = mi.UInt32(si.prim_index) // 2 if hit else self.index_of_uv(si.uv, self.count)
        return self._patch_of(index, active)[1]

    # -- what photometric_direct walks -------------------------------------------------
    walk_kind = "panels"

    def walk_count(self):
        self._prepare()
        return self.count

    def walk_panel(self, index, settings):
        """Panel ``index`` (a UInt32 per lane): its bintree source (with the walk's
        ``settings``) and its radiance function ``radiance(si, w, cos_s)``."""
        self._prepare()
        src, patch = self._patch_of(index, True, settings)
        return src, lambda si, w, cos_s: self.emission(si, patch, w, cos_s, mi.Bool(True))

    # -- direct sampling ---------------------------------------------------------------
    def sample_direction(self, it, sample, active=True):
        index, prob, xi = self._choose(it, sample, active)
        src, patch = self._patch_of(index, active)
        u, v, p, w, dist, cos_s, area_pdf, ok = src.sample_point(it.p, it.n, (xi.x, xi.y), active)
        area_pdf *= prob
        ok &= area_pdf > 0
        ds = direction_sample(self, it, p, src.jit.n, mi.Point2f(2.0 * mi.Float(index) + u, v), w, dist,
                              dr.select(ok, area_pdf * dist * dist / cos_s, 0.0), False)
        radiance = self.emission(surface_interaction(it.wavelengths, p, src.jit.n, ds.uv), patch, -w, cos_s, ok)
        return ds, dr.select(ok, radiance * cos_s / (area_pdf * dist * dist), 0.0)

    def pdf_direction(self, it, ds, active=True):
        self._prepare()
        index = self.index_of_uv(ds.uv, self.count)
        src, _ = self._panel(index, active)
        return self.selection_pdf(it, index, active) * src.pdf_point(it.p, it.n, ds.p, active)

    def eval_direction(self, it, ds, active=True):
        """Radiance of the sample's panel toward ``it``. Differentiated (prb recomputes a
        detached light sample's contribution through this), the sample point keeps its place
        (u, v) on the moving panel: the radiance × its geometric term over the term's detached
        value, so the panel's corners get the gradient of the light they give (1 in value)."""
        self._prepare()
        index = self.index_of_uv(ds.uv, self.count)
        src, patch = self._patch_of(index, active)
        si = surface_interaction(it.wavelengths, ds.p, ds.n, ds.uv)
        if not dr.grad_enabled(src.jit.o, src.jit.U, src.jit.V):
            return self.emission(si, patch, -ds.d, -dr.dot(ds.d, src.jit.n), active)
        u, v = src.uv(dr.detach(ds.p))
        moving = src.point(dr.detach(u), dr.detach(v))
        p = mi.Point3f(dr.detach(ds.p) + (moving - dr.detach(moving)))
        d = mi.Vector3f(p - it.p)
        dist2 = dr.squared_norm(d)
        w = d * dr.rsqrt(dist2)
        cos_s = -dr.dot(w, src.jit.n)
        n = mi.Vector3f(it.n)
        cos_r = dr.select(dr.squared_norm(n) > 0, dr.abs(dr.dot(n, w)), 1.0)
        geometric = cos_s * cos_r * src.jit.N / dist2
        ratio = dr.select(dr.detach(geometric) > 0, geometric / dr.detach(geometric), 0.0)
        return self.emission(si, patch, -w, cos_s, active) * ratio

    # -- emission sampling (light tracing) ---------------------------------------------
    def _pick(self, sample, active):
        """A panel ∝ its flux, its probability, and a point on it (uniform by area)."""
        self._prepare()
        index, x, pmf = self.flux_distribution.sample_reuse_pmf(sample.x, active)
        src, patch = self._patch_of(index, active)
        u, v = dr.clip(x, 0.0, 1.0), sample.y
        return index, pmf, src, patch, u, v

    def emission_point(self, sample, active):
        index, pmf, src, patch, u, v = self._pick(sample, active)
        inv_density = dr.select(pmf > 0, src.jit.area / dr.maximum(pmf, 1e-38), 0.0)
        return src.point(u, v), patch, mi.Point2f(2.0 * mi.Float(index) + u, v), inv_density

    def sample_position(self, time, sample, active=True):
        index, pmf, src, _, u, v = self._pick(sample, active)
        ps = dr.zeros(mi.PositionSample3f)
        ps.p = src.point(u, v)
        ps.n = mi.Normal3f(src.jit.n)
        ps.uv = mi.Point2f(2.0 * mi.Float(index) + u, v)
        ps.time = time
        ps.pdf = pmf * src.jit.inv_area
        ps.delta = mi.Bool(False)
        return ps, dr.select(active & (pmf > 0), dr.rcp(ps.pdf), 0.0)

    def pdf_position(self, ps, active=True):
        self._prepare()
        index = self.index_of_uv(ps.uv, self.count)
        src, _ = self._panel(index, active)
        return dr.select(active, self.flux_distribution.eval_pmf_normalized(index, active) * src.jit.inv_area, 0.0)

    def bbox(self):
        return self.get_shape().bbox()

    # -- parameters --------------------------------------------------------------------
    def traverse(self, callback):
        mi.Emitter.traverse(self, callback)
        self.put_emission(callback)              # scale, filename, radiance or intensity
        if self.get_shape() is not None:           # (none yet while the emitter loads alone)
            self._prepare()
            if self.dimming is not None:
                callback.put("dimming", self.dimming, mi.ParamFlags.Differentiable)

    def emission_changed(self, keys):
        self.recheck_after_edit()
        if self.dimming is not None:
            dr.make_opaque(self.dimming)
        # the tree and the flux distribution follow the panels' corners, dimming and scale
        self._brightness()

    def to_string(self):
        source = self.filename or "Lambertian"
        count = self.count if self.prepared else "?"
        return f"PhotometricPanels[filename=\"{source}\", panels={count}, selection={self.selection}]"


def define():
    """``PhotometricPanels`` as a Mitsuba emitter of the current variant."""
    return variant_class(mi.Emitter, PhotometricPanels)
