"""``python -m axlewatch`` runs the command line."""

import sys

from axlewatch.cli import main

sys.exit(main())
