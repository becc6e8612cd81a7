"""`python -m surfgrasp.cli ...`: the same command line as the `surfgrasp` script."""

import sys

from surfgrasp.cli import main

sys.exit(main())
