"""``python -m allocator.cli``: the same as the ``eye-alloc`` console script (``.venv/bin/eye-alloc``)."""

import sys

from . import main

sys.exit(main())
