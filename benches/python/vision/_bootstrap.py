"""Put ``python/`` of this checkout first on ``sys.path`` so the benches use its ``ttwr``.

The compiled bindings must be installed (``maturin develop``); ``ttwr.vision`` itself only
needs numpy and OpenCV, the loop bench needs ``ttwr.Stepper``.
"""

from __future__ import annotations

import sys
from pathlib import Path

_PY = Path(__file__).resolve().parents[3] / "python"
if str(_PY) not in sys.path:
    sys.path.insert(0, str(_PY))
