"""``python -m pkm_dynamics ...`` is the ``pkm-dynamics`` command."""

import sys

from .cli import main

sys.exit(main())
