"""``python -m geomspline`` runs the ``geomspline`` command."""

import sys

from .cli import main

sys.exit(main())
