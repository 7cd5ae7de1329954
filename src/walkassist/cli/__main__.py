"""``python -m walkassist.cli``: the ``walkassist`` command."""

import sys

from .commands import main

sys.exit(main())
