"""`python -m surfgrasp.cli ...`: the same command line as the `surfgrasp` script."""

from surfgrasp.cli.app import entry

entry()
