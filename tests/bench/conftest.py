"""The harness tests' shared helpers (``tests/bench/helpers/``: toy planners, suites, sweep and
results builders) are importable by their module names, here and in the worker processes the
tests start (which inherit ``sys.path``)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "helpers"))
