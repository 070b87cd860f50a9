"""``python -m deepsea_gym`` is the ``deepsea`` command."""

import sys

from .cli import main

sys.exit(main())
