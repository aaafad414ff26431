"""``python -m allocator``: the same as the ``eye-alloc`` console script (``python -m allocator.cli`` too)."""

import sys

from .cli import main

sys.exit(main())
