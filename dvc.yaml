# Stages read only their deps and params and write only their outs (see surfgrasp/paths.py).
# `tracking` params never change an artifact and are deliberately not stage params.
stages:
  prepare:
    cmd: python stages/prepare.py
    deps:
      - stages/prepare.py
      - surfgrasp/objects
      - surfgrasp/pipeline/prepare.py
    params:
      - data.prepare
    outs:
      - data/meshes
      - artifacts/traces/prepare.rrd
    metrics:
      - metrics/prepare.json:
          cache: false

  sample:
    cmd: python stages/sample.py
    deps:
      - stages/sample.py
      - data/meshes
      - surfgrasp/sdf
      - surfgrasp/pipeline/sample.py
    params:
      - data.sdf
    outs:
      - data/sdf
      - artifacts/traces/sample.rrd
    metrics:
      - metrics/sample.json:
          cache: false
