"""``python -m gaitsynth``: the command line."""

import sys

from gaitsynth.cli import main

sys.exit(main())
