"""``python -m bunker_exudyn ...``: the same as the ``bunker-exudyn`` command."""
import sys

from bunker_exudyn.cli import main

sys.exit(main())
