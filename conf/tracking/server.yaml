# `tracking=server`: log to an MLflow tracking server (database backend) instead of the
# sqlite file at the project root - what jobs on other machines need (docs/cluster.md).
defaults:
  - default
  - _self_

tracking_uri: ${oc.env:SURFGRASP_MLFLOW_URI,http://127.0.0.1:5000}
