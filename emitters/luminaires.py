"""Luminaires from files: one shared, cached reconstruction per file and settings, the emission
parameters of a luminaire (scale, colour, file) as Mitsuba sees them, and their edits."""

import collections
import os
import threading

import drjit as dr
import mitsuba as mi
import numpy as np

import photometry
from photometry import opening

from .properties import choice, number, plugin_error
from .sampling.directions import DirectionSampler

def filename_value(name):
    """A file name as the value of a luminaire's ``filename`` in ``mi.traverse``: its UTF-8 bytes
    as ``mi.UInt8`` (Mitsuba's scene parameters hold Dr.Jit types, not strings).
    ``params["lamp.filename"] = emitters.filename_value("other.ies")``."""
    return mi.UInt8(list(os.fsencode(str(name))))


def filename_text(value):
    """The file name held by a ``filename`` parameter (``filename_value``'s inverse)."""
    return os.fsdecode(bytes(np.array(value, dtype=np.uint8).ravel().tolist()))


def texture_luminance(texture):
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


def color_norm(emitter, key=None):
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
    lum = texture_luminance(emitter.intensity)
    ref = texture_luminance(white)
    if not lum > 0:
        raise photometry.PhotometryError(f"{type(emitter).__name__}: 'intensity' has zero luminance: it would "
                                         "switch the luminaire off (use scale=0 for that, or raw_intensity=true)")
    if key is not None:
        _COLOR_NORMS[cache_key] = ref / lum
    return ref / lum


def intensity_key(props):
    """The ``intensity`` as the scene wrote it ("" when absent: the default white)."""
    return props.as_string("intensity") if "intensity" in props else ""


def prepare_pose_gradients(solids):
    """Bake the gradient tables of the baked solids among ``solids`` (and of a
    ``StackedOctahedral``): lookups inside symbolic loops (prb's) differentiate through them.
    Called from ``parameters_changed`` when a pose carries gradients, outside any symbolic
    region, so only a pose being differentiated pays for the bake."""
    for solid in solids:
        if hasattr(solid, "prepare_gradients"):
            solid.prepare_gradients()


class SharedLuminaire:
    """What an emitter built from a file keeps of it (``load_file``): the shared ``Luminaire``,
    read through ``solid`` and ``sampler`` (None for a Lambertian or isotropic source), the file
    name as a scene parameter (``put_filename``, ``reload_file``) and the checked ``scale``."""

    @property
    def solid(self):
        return None if self.luminaire is None else self.luminaire.solid

    @property
    def sampler(self):
        return None if self.luminaire is None else self.luminaire.sampler

    def load_file(self, props, settings):
        """The shared luminaire of ``self.filename``: its model now (parsed, so a bad file fails
        at load) and its reconstructed solid and direction sampler once fitted."""
        tilt = float(props.get("tilt_deg", 0.0))
        self.file_options = (tilt, settings)           # what a new filename is loaded with
        self.filename_bytes = None        # made at first traverse: no Dr.Jit work while loading
        return load_luminaire(self.filename, tilt_deg=tilt, **settings)

    def put_filename(self, callback):
        """``filename`` in ``traverse``, for a luminaire built from a file."""
        if self.luminaire is not None:
            if self.filename_bytes is None:
                self.filename_bytes = filename_value(self.filename)
            callback.put("filename", self.filename_bytes, mi.ParamFlags.NonDifferentiable)

    def reload_file(self, plugin, keys):
        """After a ``filename`` edit: the luminaire of the new file, with the settings it was built
        with (resolved by Mitsuba's file resolver: absolute, or relative to the working directory
        and the resolver's paths). A missing or bad file is refused and the old one kept."""
        if keys and "filename" not in keys or self.luminaire is None or self.filename_bytes is None:
            return
        name = filename_text(self.filename_bytes)
        if name == self.filename:
            return
        if not name:
            self.filename_bytes = filename_value(self.filename)
            raise plugin_error(plugin, "filename", "cannot be emptied (a luminaire built from a file keeps one)")
        tilt, settings = self.file_options
        try:
            self.luminaire = load_luminaire(name, tilt_deg=tilt, **settings)
        except Exception:
            self.filename_bytes = filename_value(self.filename)
            raise
        self.filename = name

    def set_scale(self, plugin, props):
        """The differentiable ``scale`` (≥ 0) from the properties."""
        scale = number(props, plugin, "scale", 1.0, low=0.0)
        self.scale = mi.Float(scale)
        dr.make_opaque(self.scale)
        self.accepted_scale = np.array([scale], dtype=np.float32)

    def checked_scale(self, plugin, keys):
        """``scale`` after an edit through ``mi.traverse``: refused when negative (a luminaire
        emits no negative light), naming plugin and parameter; the last accepted value is kept
        then, so the scene stays as it was."""
        if keys and "scale" not in keys:
            return
        values = np.array(dr.detach(self.scale), dtype=np.float64).ravel()
        low = float(values.min()) if values.size else 0.0
        if not low >= 0.0:
            mi.set_property(self.scale, type(self.scale)(self.accepted_scale))   # mi.traverse wrote into it
            raise plugin_error(plugin, "scale", f"must be ≥ 0, got {low:g}")
        self.accepted_scale = values.astype(np.float32)


OPENING_CHOICES = ("file", "none") + opening.KINDS


def luminous_opening(props, plugin, luminaire):
    """The opening a luminaire shows to cameras and glare calculations (``photometry.opening``):
    ``opening`` "file" (the default: as the file states it, a stated default sphere where it
    states none; none for a luminaire without a file), "none", or a kind given with
    ``opening_width``, ``opening_length``, ``opening_height`` in metres (a disk, sphere or
    cylinder given one diameter as ``opening_width`` is round)."""
    kind = choice(props, plugin, "opening", OPENING_CHOICES, "file")
    if kind == "none" or (kind == "file" and luminaire is None):
        return None
    if kind == "file":
        return opening.from_file(luminaire.model.luminous_opening, luminaire.model.path)
    w, l, h = (number(props, plugin, f"opening_{axis}", 0.0, low=0.0) for axis in ("width", "length", "height"))
    if kind in ("disk", "sphere", "vertical_cylinder", "horizontal_cylinder_x", "horizontal_cylinder_y"):
        l = l or w
        h = h or (w if kind in ("sphere", "horizontal_cylinder_y") else l if kind == "horizontal_cylinder_x" else h)
    try:
        return opening.Opening(kind, w, l, h)
    except ValueError as e:
        raise plugin_error(plugin, "opening", str(e)) from None


def resolve(filename):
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
        if self._solid is None:           # (read at every trace of every luminaire: no lock once built)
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

