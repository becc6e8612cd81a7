"""`python -m surfgrasp.cli ...`: the same command line as the `surfgrasp` script."""

import sys

from surfgrasp.cli.app import main

sys.exit(main())
