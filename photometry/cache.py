"""A persistent cache of reconstructed solids, so a script that starts again loads its
luminaires in well under a second instead of refitting every file.

Entries are keyed by the SHA-256 of the file's bytes (not its name or date), the lamp tilt,
the reconstruction settings and ``VERSION`` (raised whenever the reconstruction changes
what it computes), and live in ``$PHOTOMETRY_CACHE_DIR``, else
``$XDG_CACHE_HOME/mitsuba-photometric``, else ``~/.cache/mitsuba-photometric``;
``PHOTOMETRY_CACHE=0`` turns the cache off. Writers write a temporary file and rename it
into place (atomic on one file system), so concurrent writers and readers never see half an
entry; an entry that cannot be read back whole is refitted with a warning and replaced.
A cached solid is bit-identical to a fresh fit: the same float64 weights and float32 tables.
"""

import hashlib
import json
import os
import tempfile
import warnings

import numpy as np

from .errors import PhotometryWarning

VERSION = 8


def directory():
    if os.environ.get("PHOTOMETRY_CACHE", "1") == "0":
        return None
    base = os.environ.get("PHOTOMETRY_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = os.path.join(xdg, "mitsuba-photometric")
    return base


def key(raw, tilt_deg, settings):
    h = hashlib.sha256()
    h.update(raw)
    h.update(json.dumps({"tilt_deg": float(tilt_deg), "settings": sorted((k, repr(v)) for k, v in settings.items()),
                         "version": VERSION}).encode())
    return h.hexdigest()


def _arrays(solid):
    """Everything a solid needs besides its model, as named numpy arrays."""
    base = getattr(solid, "solid", solid)
    out = {"symmetry": np.array(base.domain.symmetry), "method": np.array(base.method),
           "fit_time": np.array(base.fit_time), "nodes": base.nodes, "node_values": base.node_values,
           "n_levels": np.array(len(base.levels))}
    for i, lv in enumerate(base.levels):
        out[f"l{i}_scalars"] = np.array([lv.alpha, lv.omp])
        out[f"l{i}_centres"], out[f"l{i}_weight"], out[f"l{i}_flux_coef"] = lv.centres, lv.weight, lv.flux_coef
        out[f"l{i}_stats"] = np.array(json.dumps(lv.stats))
    if solid is not base:
        out["baked_resolution"] = np.array([solid.n_theta, solid.n_phi])
        out["baked_table"] = solid.table
        if solid.octahedral is not None:
            out["baked_octahedral"] = solid.octahedral
        if solid.meridian is not None:
            out["baked_meridian"] = solid.meridian
    return out


def _solid(model, a):
    from .reconstruction import Domain, Level
    from .solid import BakedSolid, Solid
    domain = Domain(model, str(a["symmetry"]), trim=str(a["method"]) == "lsq")
    levels = []
    for i in range(int(a["n_levels"])):
        alpha, omp = (float(x) for x in a[f"l{i}_scalars"])
        levels.append(Level(alpha, omp, a[f"l{i}_centres"], a[f"l{i}_weight"], a[f"l{i}_flux_coef"],
                            json.loads(str(a[f"l{i}_stats"]))))
    solid = Solid(model, domain, levels, method=str(a["method"]), fit_time=float(a["fit_time"]),
                  nodes=a["nodes"], node_values=a["node_values"])
    if "baked_resolution" in a:
        octahedral, meridian = (a[k] if k in a else None for k in ("baked_octahedral", "baked_meridian"))
        solid = BakedSolid(solid, tuple(int(x) for x in a["baked_resolution"]),
                           tables=(a["baked_table"], octahedral, meridian))
    return solid


def load(model, entry):
    """The cached solid of ``entry`` (a key), or None; a damaged entry warns and is removed."""
    folder = directory()
    if folder is None:
        return None
    path = os.path.join(folder, entry + ".npz")
    if not os.path.exists(path):
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            return _solid(model, {k: data[k] for k in data.files})
    except Exception as e:   # truncated, overwritten, foreign: never used
        warnings.warn(f"{model.path}: damaged reconstruction cache entry {path} ({type(e).__name__}: {e}); "
                      "refitting", PhotometryWarning)
        try:
            os.unlink(path)
        except OSError:
            pass
        return None


def store(solid, entry):
    folder = directory()
    if folder is None:
        return None
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=entry[:16], suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **_arrays(solid))
        os.replace(tmp, os.path.join(folder, entry + ".npz"))
        return os.path.join(folder, entry + ".npz")
    except OSError:          # a read-only or full cache directory only costs the next run a fit
        try:
            os.unlink(tmp)
        except (OSError, UnboundLocalError):
            pass
        return None


def kernel_settings(settings):
    """The settings of the kernel fit a solid of ``settings`` is made from (a baked solid is a
    table of that fit, whatever its resolution)."""
    out = dict(settings, mode="kernel")
    out.pop("resolution", None)
    return out


def solid(model, raw, tilt_deg, settings):
    """``(solid, hit)``: the reconstructed solid of a model read from ``raw``, from the cache
    when an entry exists (hit), else made and stored: a baked solid from the cached kernel fit
    of the same settings where there is one (the bake evaluates Dr.Jit, so it is not a hit),
    else from a fit, which is stored too (the kernel mode, as ``photometric design`` asks for
    it, then finds it)."""
    baked = settings.get("mode", "kernel") == "baked"
    fit_entry = key(raw, tilt_deg, kernel_settings(settings))
    entry = key(raw, tilt_deg, settings) if baked else fit_entry
    cached = load(model, entry)
    if cached is not None:
        return cached, True
    kernel = load(model, fit_entry) if baked else None
    if kernel is None:
        kernel = model.reconstruct(**kernel_settings(settings))
        store(kernel, fit_entry)
    if not baked:
        return kernel, False
    made = kernel.baked(settings.get("resolution", "auto"))
    store(made, entry)
    return made, False


def reconstruct(path, tilt_deg=0.0, **settings):
    """``(model, solid, hit)``: the file's model and its reconstructed solid (see ``solid``)."""
    from . import load as load_file, read_bytes
    raw = read_bytes(path)
    model = load_file(path, tilt_deg=tilt_deg, raw=raw)
    return (model, *solid(model, raw, tilt_deg, settings))
