"""``cq_biharmonic.files`` is :mod:`cq_biharmonic.app.files` (STEP/BREP reading and
writing), kept importable under its first name: both names are the same module."""
import sys

from .app import files as _files

sys.modules[__name__] = _files
