"""Mitsuba 3 plugins for photometric luminaires, and the ``photometric`` CLI.

``import emitters; emitters.register()`` after ``mi.set_variant(...)`` registers
every plugin of this project for the current variant (calling it again is safe,
also after switching variants).
"""

import photometry  # noqa: F401  (configures LLVM before Dr.Jit initialises)

_REGISTERED = {}


def register():
    """Register every plugin for the current Mitsuba variant; returns the classes."""
    import drjit as dr
    import mitsuba as mi
    photometry.llvm.check_drjit()
    variant = mi.variant()
    if variant is None:
        raise RuntimeError("call mi.set_variant(...) before emitters.register()")
    if variant not in _REGISTERED:
        from . import area, cylinder, direct, point
        classes = {"photometric_point": point.define(mi, dr), "photometric_area": area.define(mi, dr),
                   "photometric_cylinder": cylinder.define(mi, dr)}
        for name, cls in classes.items():
            mi.register_emitter(name, cls)
        integrator = direct.define(mi, dr)
        mi.register_integrator("photometric_direct", lambda props: integrator(props))
        classes["photometric_direct"] = integrator
        _REGISTERED[variant] = classes
    return _REGISTERED[variant]
