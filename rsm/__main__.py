"""``python -m rsm COMMAND ...``: the same command line as the ``rsm`` script (rsm.cli.main).
The one module outside rsm/cli that imports it: it is the entry point, above every package."""
import sys

from rsm.cli import main

sys.exit(main())
