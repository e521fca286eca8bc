"""``python -m taichi_dem COMMAND [ARGS]``: the same as the ``taichi-dem`` console script."""

import sys

from .apps.main import main

sys.exit(main())
