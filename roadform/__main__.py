"""``python -m roadform``: same as the ``roadform`` console script."""

import sys

from .cli import main

sys.exit(main())
