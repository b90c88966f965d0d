"""``python -m sphframe.plot``: the ``sphframe-plot`` command."""
import sys

from sphframe.plot.cli import main

sys.exit(main())
