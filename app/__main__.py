"""``python -m app``: the same as the ``fibersim-app`` command."""

from .server import main

raise SystemExit(main())
