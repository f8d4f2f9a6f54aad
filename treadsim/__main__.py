"""``python -m treadsim`` is the ``treadsim`` command."""

from .cli import main

raise SystemExit(main())
