"""``python -m autotamp``: the same as the ``autotamp`` command."""

import sys

from autotamp.cli import main

sys.exit(main())
