"""What every photometric plugin shares: file loading with a cache, reconstruction
settings from scene properties, and direction sampling from a baked solid."""

import collections
import math
import os
import threading
import warnings

import numpy as np

import photometry

# Rec. 709 / sRGB luminance weights: Y of a linear RGB value, in cd/m² for radiance in cd/m².
LUMA = np.array([0.2126, 0.7152, 0.0722])
RECONSTRUCTION_DEFAULTS = {"levels": None, "tolerance": 0.008, "mode": "baked", "method": "lsq"}


def spectral_tools(mi, dr):
    """``shifted(sample)``: one sample spread over the wavelength channels (Mitsuba's
    math::sample_shifted, which Python does not expose)."""
    Wavelength = type(dr.zeros(mi.SurfaceInteraction3f).wavelengths)
    n_wavelengths = dr.size_v(Wavelength)

    def _frac(x):
        return x - dr.floor(x)

    def shifted(sample):
        if n_wavelengths <= 0:
            return dr.zeros(Wavelength)
        return Wavelength(*[_frac(sample + i / n_wavelengths) for i in range(n_wavelengths)])
    return shifted


def texture_arrays(mi, dr, texture):
    """The Dr.Jit arrays among a texture's parameters (what a gradient could be enabled on)."""
    return [v for _, v in mi.traverse(texture).items() if dr.is_array_v(v)]


def checked_scale(emitter, plugin, keys, name="scale"):
    """A luminaire's ``scale`` after an edit through ``mi.traverse``: refused when negative (a
    luminaire emits no negative light), naming plugin and parameter; the last accepted value is
    kept then, so the scene stays as it was."""
    import drjit as dr
    import mitsuba as mi
    value = getattr(emitter, name)
    if keys and name not in keys:
        return
    values = np.array(dr.detach(value), dtype=np.float64).ravel()
    low = float(values.min()) if values.size else 0.0
    if not low >= 0.0:
        previous = getattr(emitter, "accepted_" + name, None)
        if previous is not None:         # mi.traverse wrote into the emitter's own array: write back
            mi.set_property(value, type(value)(previous))
        raise plugin_error(plugin, name, f"must be ≥ 0, got {low:g}")
    setattr(emitter, "accepted_" + name, values.astype(np.float32))


def checked_emission(emitter, plugin, keys, name):
    """A luminaire's colour (``intensity`` or ``radiance``) after an edit through
    ``mi.traverse``: refused when a channel or wavelength is negative, naming plugin and
    parameter."""
    import drjit as dr
    import mitsuba as mi
    texture = getattr(emitter, name, None)
    if texture is None or (keys and not any(k == name or k.startswith(name + ".") for k in keys)):
        return
    si = dr.zeros(mi.SurfaceInteraction3f, 95 if mi.is_spectral else 1)
    if mi.is_spectral:
        lam = np.linspace(360.0, 830.0, 95)
        si.wavelengths = type(si.wavelengths)(*[mi.Float(lam)] * dr.size_v(si.wavelengths))
    low = float(np.min(np.array(dr.detach(texture.eval(si)))))
    if not low >= 0.0:
        raise plugin_error(plugin, name, f"must be ≥ 0, got {low:g}")


def plugin_error(plugin, parameter, problem):
    """The error of a bad plugin parameter, naming both, as Mitsuba's own plugins do."""
    return photometry.PhotometryError(f"{plugin}: parameter '{parameter}' {problem}")


def choice(props, plugin, name, allowed, default):
    value = str(props.get(name, default))
    if value not in allowed:
        raise plugin_error(plugin, name, f"must be one of {', '.join(repr(a) for a in allowed)}, got {value!r}")
    return value


def number(props, plugin, name, default, kind=float, low=None, high=None, low_open=False):
    """A numeric parameter within [low, high] (low excluded with ``low_open``)."""
    try:
        value = kind(props.get(name, default))
    except (TypeError, ValueError):
        raise plugin_error(plugin, name, f"must be a number, got {props.get(name)!r}") from None
    bad = (low is not None and (value <= low if low_open else value < low)) or (high is not None and value > high)
    if bad or value != value:
        lo = "" if low is None else f"{'>' if low_open else '≥'} {low:g}"
        hi = "" if high is None else f"≤ {high:g}"
        raise plugin_error(plugin, name, f"must be {' and '.join(x for x in (lo, hi) if x)}, got {value:g}")
    return value


def renamed(props, plugin, old, new):
    """A parameter's deprecated name, still read for one release, with a warning."""
    if old in props:
        warnings.warn(f"{plugin}: parameter '{old}' is deprecated, use '{new}'", DeprecationWarning, stacklevel=3)
        return props[old]
    return None


def reconstruction_settings(props, plugin="photometric luminaire", mode_key="mode"):
    """Reconstruction settings from Mitsuba properties (levels, tolerance, mode, method,
    resolution), checked against what each allows."""
    out = dict(RECONSTRUCTION_DEFAULTS)
    if "levels" in props:
        out["levels"] = number(props, plugin, "levels", 1, int, 1, 12)
    if "tolerance" in props:
        out["tolerance"] = number(props, plugin, "tolerance", 0.008, float, 0.0, 0.5, low_open=True)
    if mode_key in props:
        out["mode"] = choice(props, plugin, mode_key, ("baked", "kernel"), "baked")
    if "method" in props:
        out["method"] = choice(props, plugin, "method", ("lsq", "published"), "lsq")
    if "resolution" in props:
        n = number(props, plugin, "resolution", 181, int, 2, 4001)
        out["resolution"] = (n, 2 * n - 1)
    return out


def subdivision_settings(props, plugin, threshold_sr=0.02, depth=20, splits=None):
    """The solid-angle bintree's settings of an emitter or of photometric_direct (its depth is
    ``subdivision_depth``; ``max_depth`` is its deprecated name on the emitters)."""
    old = renamed(props, plugin, "max_depth", "subdivision_depth") if plugin != "photometric_direct" else None
    settings = {"threshold_sr": number(props, plugin, "threshold_sr", threshold_sr, float, 0.0, 4 * math.pi,
                                       low_open=True),
                "max_depth": number({"subdivision_depth": old} if old is not None else props, plugin,
                                    "subdivision_depth", depth, int, 0, 40),
                "point_ratio": number(props, plugin, "point_ratio", 5.0, float, 0.0, low_open=True)}
    if splits:
        settings["split"] = choice(props, plugin, "split", splits, splits[0])
    return settings


def constant_texture(emitter, plugin, props, name):
    """An emissive colour or spectrum; a spatially varying texture is refused at load (a
    luminaire's emission is the file's, uniform over its surface), and so is a negative value or
    colour component (read from the property itself: no Dr.Jit evaluation while loading)."""
    if name in props:
        raw = props.get(name)
        try:
            low = min(float(v) for v in (raw if hasattr(raw, "__len__") else [raw]))
        except (TypeError, ValueError):
            low = None                      # a spectrum or texture plugin: checked when edited
        if low is not None and not low >= 0.0:
            raise plugin_error(plugin, name, f"must be ≥ 0, got {low:g}")
    texture = props.get_emissive_texture(name, 1.0)
    if texture.is_spatially_varying():
        raise plugin_error(plugin, name, "must be a constant colour or spectrum, not a spatially varying texture")
    return texture


def luminaire(filename, props, settings=None, emitter=None):
    """The shared luminaire of a file: its model now (parsed, so a bad file fails at load) and
    its reconstructed solid and direction sampler once fitted (``Luminaire.solid``/``.sampler``).
    With ``emitter``, what a new ``filename`` needs later (``reload_file``) is kept on it."""
    tilt, settings = float(props.get("tilt_deg", 0.0)), settings or reconstruction_settings(props)
    if emitter is not None:
        emitter.file_options = (tilt, settings)
        emitter.filename_bytes = None        # made at first traverse: no Dr.Jit work while loading
    return load_luminaire(filename, tilt_deg=tilt, **settings)


def filename_value(mi, name):
    """A file name as the value of a luminaire's ``filename`` in ``mi.traverse``: its UTF-8 bytes
    as ``mi.UInt8`` (Mitsuba's scene parameters hold Dr.Jit types, not strings).
    ``params["lamp.filename"] = emitters.filename_value(mi, "other.ies")``."""
    return mi.UInt8(list(os.fsencode(str(name))))


def filename_text(value):
    """The file name held by a ``filename`` parameter (``filename_value``'s inverse)."""
    return os.fsdecode(bytes(np.array(value, dtype=np.uint8).ravel().tolist()))


def put_filename(emitter, callback):
    """``filename`` in ``traverse``, for a luminaire built from a file."""
    import mitsuba as mi
    if getattr(emitter, "luminaire", None) is not None:
        if emitter.filename_bytes is None:
            emitter.filename_bytes = filename_value(mi, emitter.filename)
        callback.put("filename", emitter.filename_bytes, mi.ParamFlags.NonDifferentiable)


def reload_file(emitter, plugin, keys):
    """After a ``filename`` edit: the luminaire of the new file, with the settings it was built
    with (resolved by Mitsuba's file resolver: absolute, or relative to the working directory
    and the resolver's paths). A missing or bad file is refused and the old one kept."""
    if keys and "filename" not in keys or getattr(emitter, "luminaire", None) is None \
            or emitter.filename_bytes is None:
        return
    import mitsuba as mi
    name = filename_text(emitter.filename_bytes)
    if name == emitter.filename:
        return
    if not name:
        emitter.filename_bytes = filename_value(mi, emitter.filename)
        raise plugin_error(plugin, "filename", "cannot be emptied (a luminaire built from a file keeps one)")
    tilt, settings = emitter.file_options
    try:
        emitter.luminaire = load_luminaire(name, tilt_deg=tilt, **settings)
    except Exception:
        emitter.filename_bytes = filename_value(mi, emitter.filename)
        raise
    emitter.filename = name


def load_emission(emitter, props, plugin, settings=None):
    """The emission of a surface luminaire from its properties: with ``filename`` the
    reconstructed solid, its direction sampler and the ``intensity`` colour, else the
    Lambertian ``radiance``; also the differentiable ``scale`` and the grazing cap. An area
    luminaire takes its placement from its shape: a ``to_world`` of its own is refused."""
    import drjit as dr
    import mitsuba as mi
    if "to_world" in props:
        raise plugin_error(plugin, "to_world", "is not allowed: the luminaire takes its placement from its shape "
                                               "(set to_world on the shape)")
    scale = number(props, plugin, "scale", 1.0, low=0.0)
    emitter.scale = mi.Float(scale)
    dr.make_opaque(emitter.scale)
    emitter.accepted_scale = np.array([scale], dtype=np.float32)
    emitter.filename = props.get("filename", "")
    emitter.grazing_cos = number(props, plugin, "grazing_cos", 0.01, float, 0.0, 1.0, low_open=True)
    emitter.raw_intensity = bool(props.get("raw_intensity", False))
    if emitter.filename:
        emitter.intensity = constant_texture(emitter, plugin, props, "intensity")
        emitter.luminaire = luminaire(emitter.filename, props, settings or reconstruction_settings(props, plugin),
                                      emitter=emitter)
    else:
        emitter.radiance = constant_texture(emitter, plugin, props, "radiance")
        emitter.luminaire = None
    emitter.color_norm = color_norm(mi, dr, emitter, intensity_key(props))


def texture_luminance(mi, dr, texture):
    """Luminance of a constant emissive texture (RGB: Y of its colour; spectral: ∫ S ȳ dλ on a
    5 nm grid), in the units Mitsuba's white emissive texture of value 1 has."""
    if mi.is_spectral:
        lam = np.arange(360.0, 830.1, 5.0)
        si = dr.zeros(mi.SurfaceInteraction3f, len(lam))
        si.wavelengths = type(si.wavelengths)(*[mi.Float(lam)] * dr.size_v(si.wavelengths))
        value = np.array(texture.eval(si))
        value = value[0] if value.ndim > 1 else value
        return float(np.sum(value * np.array(mi.cie1931_y(mi.Float(lam)))))
    value = texture.eval(dr.zeros(mi.SurfaceInteraction3f))
    return float(np.array(mi.luminance(value) if mi.is_rgb else value[0]).ravel()[0])


_COLOR_NORMS = {}


def color_norm(mi, dr, emitter, key=None):
    """The factor that gives a file luminaire's ``intensity`` colour unit luminance, so a warm
    tint keeps the file's candela (pbrt-v4 does the same for photometric lights); 1 with
    ``raw_intensity`` (the colour multiplies the candela as given), without a file, or for the
    default white. ``key`` (the colour as the scene wrote it) shares one evaluation among
    luminaires of one colour: evaluating Dr.Jit on a loader thread lets it run other loader tasks
    meanwhile, so constructions must evaluate as little as possible (see ``Luminaire``)."""
    if emitter.luminaire is None or emitter.raw_intensity or key == "":
        return 1.0
    cache_key = (mi.variant(), key)
    if key is not None and cache_key in _COLOR_NORMS:
        return _COLOR_NORMS[cache_key]
    white = mi.Properties().get_emissive_texture("white", 1.0)
    lum = texture_luminance(mi, dr, emitter.intensity)
    ref = texture_luminance(mi, dr, white)
    if not lum > 0:
        raise photometry.PhotometryError(f"{type(emitter).__name__}: 'intensity' has zero luminance: it would "
                                         "switch the luminaire off (use scale=0 for that, or raw_intensity=true)")
    if key is not None:
        _COLOR_NORMS[cache_key] = ref / lum
    return ref / lum


def intensity_key(props):
    """The ``intensity`` as the scene wrote it ("" when absent: the default white)."""
    return props.as_string("intensity") if "intensity" in props else ""


def shares_luminaire(cls):
    """Give an emitter class ``solid`` and ``sampler`` read through its shared ``luminaire``
    (None for a Lambertian or isotropic source)."""
    cls.solid = property(lambda self: None if self.luminaire is None else self.luminaire.solid)
    cls.sampler = property(lambda self: None if self.luminaire is None else self.luminaire.sampler)
    return cls


def put_emission(emitter, callback):
    """``traverse`` of a surface luminaire: its scale and its radiance or intensity texture."""
    import mitsuba as mi
    callback.put("scale", emitter.scale, mi.ParamFlags.Differentiable)
    put_filename(emitter, callback)
    if emitter.luminaire is None:
        callback.put("radiance", emitter.radiance, mi.ParamFlags.Differentiable)
    else:
        callback.put("intensity", emitter.intensity, mi.ParamFlags.Differentiable)


def luminaire_frame(linear):
    """World → luminaire rotation (rows X, Y, Z) of a to_world's 3×3 part: Z is the
    transformed +Z normal (M⁻ᵀ ẑ, a shape's normal), X the transformed +X made
    orthogonal to it, Y = Z × X. Scale and shear place and size a source; they never
    distort its intensity distribution."""
    m = np.asarray(linear, dtype=np.float64)
    z = np.linalg.inv(m).T @ np.array([0.0, 0.0, 1.0])
    z /= np.linalg.norm(z)
    x = m @ np.array([1.0, 0.0, 0.0])
    x = x - np.dot(x, z) * z
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])


def frame_of(mi, dr, to_world):
    """The luminaire frame of a Dr.Jit transform, as Dr.Jit vectors (differentiable in it):
    the position, and the rows X, Y, Z of the world → luminaire rotation (Z the transformed +Z
    normal, X the transformed +X made orthogonal to it, Y = Z × X), as ``luminaire_frame``."""
    z = dr.normalize(mi.Vector3f(to_world @ mi.Normal3f(0.0, 0.0, 1.0)))
    x = mi.Vector3f(to_world @ mi.Vector3f(1.0, 0.0, 0.0))
    x = dr.normalize(x - dr.dot(x, z) * z)
    return mi.Point3f(to_world @ mi.Point3f(0.0)), (x, dr.cross(z, x), z)


def prepare_pose_gradients(solids):
    """Bake the gradient tables of the baked solids among ``solids`` (and of a
    ``StackedOctahedral``): lookups inside symbolic loops (prb's) differentiate through them.
    Called from ``parameters_changed`` when a pose carries gradients, outside any symbolic
    region, so only a pose being differentiated pays for the bake."""
    for solid in solids:
        if hasattr(solid, "prepare_gradients"):
            solid.prepare_gradients()


def to_frame(mi, dr, rows, w):
    """World direction w in a frame given by Dr.Jit rows."""
    return mi.Vector3f(dr.dot(rows[0], w), dr.dot(rows[1], w), dr.dot(rows[2], w))


def from_frame(mi, dr, rows, v):
    """Frame direction v back to the world."""
    return mi.Vector3f(rows[0] * v.x + rows[1] * v.y + rows[2] * v.z)


def direction_sample(mi, dr, emitter, it, p, n, uv, d, dist, pdf, delta):
    """Mitsuba's DirectionSample3f of a light sample from ``it``: the emitter's point p (normal
    n, uv), the unit direction d to it and its distance, the sample's pdf and whether it is a delta."""
    ds = dr.zeros(mi.DirectionSample3f)
    ds.p, ds.n, ds.uv, ds.time = mi.Point3f(p), mi.Normal3f(n), mi.Point2f(uv), it.time
    ds.pdf, ds.delta, ds.emitter = mi.Float(pdf), mi.Bool(delta), mi.EmitterPtr(emitter)
    ds.d, ds.dist = mi.Vector3f(d), mi.Float(dist)
    return ds


def checked_at_first_use(emitter, read, dark):
    """``read()`` (what a surface luminaire learns from its shape at first use), and when its check
    fails, ``dark()`` first: the emitter then holds stand-in geometry and scale 0. Dr.Jit traces
    every live emitter of a variant into every render, so one that raised at each use would break
    the renders of every other scene while it lives; it raises once (in the render that used it
    first) and from then on emits nothing, with a warning."""
    if getattr(emitter, "broken", None):
        warnings.warn(f"{emitter.broken} (this luminaire emits nothing)", photometry.PhotometryWarning)
        dark()
        return
    try:
        read()
    except photometry.PhotometryError as error:
        import mitsuba as mi
        emitter.broken = str(error)
        dark()
        emitter.scale_before, emitter.scale = emitter.scale, mi.Float(0.0)
        emitter.dark_scale = emitter.scale
        raise


def recheck_after_edit(emitter):
    """An edit (``parameters_changed``) is a new try: a luminaire that failed its first-use check
    is checked again at its next use, with its own scale back unless the edit set a new one."""
    if getattr(emitter, "broken", None):
        emitter.broken = None
        if emitter.scale is emitter.dark_scale:
            emitter.scale = emitter.scale_before


def opaque(x):
    """A numpy 3-vector or scalar as an opaque Dr.Jit ``Vector3f`` / ``Float``: kernels read it
    as data, so a new value (a moved or rotated luminaire) compiles nothing."""
    import mitsuba as mi
    import drjit as dr
    x = np.asarray(x, dtype=np.float64)
    if x.ndim:
        return mi.Vector3f(*[dr.opaque(mi.Float, float(c)) for c in x])
    return dr.opaque(mi.Float, float(x))


def opaque_rows(rows):
    """The rows of a 3×3 numpy rotation as opaque Dr.Jit vectors (for ``to_frame`` /
    ``from_frame``)."""
    return tuple(opaque(row) for row in np.asarray(rows))


def offset_origin(mi, dr, p, n, d):
    """A ray origin on a surface moved off it along the normal, to the side of d, as
    Mitsuba's spawn_ray does, so the ray does not hit its own emitter at distance 0."""
    scale = (1.0 + dr.max(dr.abs(mi.Vector3f(p)))) * mi.math.RayEpsilon
    side = dr.select(dr.dot(n, d) >= 0, 1.0, -1.0)
    return mi.Point3f(mi.Vector3f(p) + mi.Vector3f(n) * (scale * side))


def resolve(filename):
    import mitsuba as mi
    path = str(mi.file_resolver().resolve(filename))
    if not os.path.isfile(path):
        raise photometry.PhotometryError(f"luminaire file not found: {filename}", filename)
    return path


class Luminaire:
    """One file's photometric model, reconstructed solid and direction sampler, shared by every
    emitter that uses the file with the same settings.

    Mitsuba's loader builds plugins as tasks on Dr.Jit's thread pool, and a thread that waits
    for a Dr.Jit kernel runs other queued tasks meanwhile, possibly another luminaire's
    construction on top of its own. So nothing here ever waits while a scene loads: the first
    emitter to ask fits the solid (once); every other one, on any thread or nested in the
    fitting one, gets this handle at once and reads the solid at first use, when loading has
    finished."""

    def __init__(self, key, model, raw):
        self.key, self.model, self._raw = key, model, raw
        self._done = threading.Event()
        self._solid = self._sampler = self._error = None

    def _build(self, settings):
        try:
            # A cache hit is numpy only; a fit runs Dr.Jit, which is why nobody waits for it.
            solid, hit = photometry.cache.solid(self.model, self._raw, self.key[2], settings)
            (CACHE_HITS if hit else FIT_COUNT)[self.key] += 1
            self._raw = None
            table = getattr(solid, "table", None)
            if table is None:
                table = solid.baked((181, 361)).table
            self._solid, self._sampler = solid, DirectionSampler(table, solid.frame)
        except BaseException as e:
            self._error = e
            raise
        finally:
            self._done.set()

    def _wait(self):
        self._done.wait()
        if self._error is not None:
            raise photometry.PhotometryError(f"the solid of this luminaire could not be built: {self._error}",
                                             self.key[0])

    @property
    def solid(self):
        self._wait()
        return self._solid

    @property
    def sampler(self):
        self._wait()
        return self._sampler


_LUMINAIRES = {}
_LOCK = threading.Lock()          # held for dictionary updates only, never around Dr.Jit work
FIT_COUNT = collections.Counter()  # fits per (path, mtime, tilt, settings, variant): 1 however many emitters
CACHE_HITS = collections.Counter()  # solids read from the persistent cache (photometry.cache) instead


def load_luminaire(filename, tilt_deg=0.0, **settings):
    """The shared ``Luminaire`` of a file and settings; the first caller fits it."""
    import mitsuba as mi
    path = resolve(filename)
    # The sampler holds Dr.Jit arrays of the current variant: one entry per variant.
    key = (path, os.path.getmtime(path), float(tilt_deg), tuple(sorted(settings.items())), mi.variant())
    with _LOCK:
        entry = _LUMINAIRES.get(key)
        if entry is not None:
            return entry
    raw = photometry.read_bytes(path)
    model = photometry.load(path, tilt_deg=tilt_deg, raw=raw)        # numpy only: no task runs meanwhile
    with _LOCK:
        entry = _LUMINAIRES.get(key)
        if entry is not None:
            return entry
        entry = _LUMINAIRES[key] = Luminaire(key, model, raw)
    try:
        entry._build(settings)
    except BaseException:
        with _LOCK:
            _LUMINAIRES.pop(key, None)       # a later load tries again
        raise
    return entry


class DirectionSampler:
    """Importance sampling of directions ∝ candela, from a (θ, φ) node table.

    Each table cell is chosen with probability ∝ (largest corner value) × (cell
    solid angle), which bounds the bilinear intensity inside it, then a direction
    uniform in solid angle within the cell; the pdf is exact and positive
    wherever the intensity is. The cell is chosen in two steps, its θ row from the
    first sample dimension and its φ column within the row from the second: one
    search over a million float32 cells resolves probabilities only down to about
    1e-7 of the total, so dim cells were picked far more often than their pmf said
    (weights ×10⁴ past a wall-washer's cut-off, a failed χ² test).
    """

    def __init__(self, table, frame):
        import mitsuba as mi
        t = np.asarray(table, dtype=np.float64)
        n_theta, n_phi = t.shape
        self.n_theta, self.n_phi = n_theta - 1, n_phi - 1
        self.dtheta, self.dphi = math.pi / self.n_theta, 2 * math.pi / self.n_phi
        corner = np.maximum(np.maximum(t[:-1, :-1], t[1:, :-1]), np.maximum(t[:-1, 1:], t[1:, 1:]))
        th = np.linspace(0.0, math.pi, n_theta)
        self.cos_edges = np.cos(th)
        omega = (self.cos_edges[:-1] - self.cos_edges[1:])[:, None] * self.dphi
        # A defensive floor keeps the pdf positive where the table underestimates
        # the solid (narrow kernels between nodes), so sampling stays unbiased.
        density = corner + 1e-3 * max(float(corner.max()), 1e-30)
        weights = density * omega
        self.rows = mi.DiscreteDistribution(mi.Float(weights.sum(axis=1).astype(np.float32)))
        # Per row, the inclusive cumulative share of each column in float32, the last exactly 1:
        # the pmf of a column is read as the difference of these same values, so it is the
        # probability the search gives it.
        cdf = np.cumsum(weights, axis=1)
        cdf = (cdf / cdf[:, -1:]).astype(np.float32)
        cdf[:, -1] = 1.0
        self.cdf = mi.Float(cdf.ravel())
        self.cell_omega = mi.Float(omega[:, 0].astype(np.float32))      # per row (float64 differences)
        self.cos_edges_dr = mi.Float(self.cos_edges.astype(np.float32))
        self.frame = frame

    def sample(self, sample2):
        """Local unit direction and its pdf (per steradian)."""
        import drjit as dr
        import mitsuba as mi
        row, u_theta, pmf_row = self.rows.sample_reuse_pmf(sample2.x)
        base = row * self.n_phi
        y = sample2.y
        col = dr.binary_search(0, self.n_phi - 1, lambda j: dr.gather(mi.Float, self.cdf, base + j) <= y)
        hi = dr.gather(mi.Float, self.cdf, base + col)
        lo = dr.select(col > 0, dr.gather(mi.Float, self.cdf, base + col - 1, col > 0), 0.0)
        pmf_col = hi - lo
        u_phi = dr.clip((y - lo) / dr.maximum(pmf_col, 1e-30), 0.0, 1.0)
        c0 = dr.gather(mi.Float, self.cos_edges_dr, row)
        c1 = dr.gather(mi.Float, self.cos_edges_dr, row + 1)
        cos_t = dr.lerp(c0, c1, u_theta)
        sin_t = dr.safe_sqrt(dr.fma(-cos_t, cos_t, 1.0))
        phi = (mi.Float(col) + u_phi) * self.dphi - math.pi
        s, c = dr.sincos(phi)
        canon = [sin_t * c, sin_t * s, cos_t]
        F = self.frame
        local = mi.Vector3f(*[sum(canon[j] * float(F[i][j]) for j in range(3) if F[i][j] != 0) for i in range(3)])
        pdf = pmf_row * pmf_col / dr.gather(mi.Float, self.cell_omega, row)
        return local, pdf
