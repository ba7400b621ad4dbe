"""`python -m compfem ...`: the command line, as the `compfem` command."""

import sys

from .cli import main

sys.exit(main())
