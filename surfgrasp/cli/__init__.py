"""The `surfgrasp` command line (surfgrasp/cli/app.py `main`; `python -m surfgrasp.cli`).

One module per command group: transfer.py (`transfer`), sim.py (`lift`, `try`), compare.py
(`compare`), sweep.py (`sweep`, handed to Hydra); common.py holds the exit codes, the
one-line errors, the argument validators and the loading of config and models shared by
them; inputs.py the checks of mesh, cloud and grasp files. This file imports nothing: a
package that imported its own modules would form an import cycle with each of them.
"""
