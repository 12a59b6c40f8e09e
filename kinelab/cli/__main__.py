"""``python -m kinelab.cli``: the command line."""

import sys

from kinelab.cli.main import main

sys.exit(main())
