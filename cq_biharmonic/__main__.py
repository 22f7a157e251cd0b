"""``python -m cq_biharmonic`` runs the command line (see :mod:`cq_biharmonic.app.cli`)."""
import sys

from .app.cli import main

sys.exit(main())
