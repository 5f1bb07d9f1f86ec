"""Mitsuba 3 plugins for photometric luminaires, and the ``photometric`` CLI.

``import emitters; emitters.register()`` after ``mi.set_variant(...)`` registers
every plugin of this project for the current variant.
"""

import photometry  # noqa: F401  (configures LLVM before Dr.Jit initialises)
