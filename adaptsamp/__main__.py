"""``python -m adaptsamp``: the command line."""

import sys

from adaptsamp.cli import main

sys.exit(main())
