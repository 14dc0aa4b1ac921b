"""``python -m ttwr.vision``: see :mod:`ttwr.vision.cli`."""

import sys

from .cli import main

sys.exit(main())
