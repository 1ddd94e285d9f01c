"""``python -m bench`` is the ``trajbench`` command."""

from bench.cli import main

raise SystemExit(main())
