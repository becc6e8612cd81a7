# `tracking=server`: log to an MLflow tracking server (database backend) instead of the
# sqlite file at the project root - what jobs on other machines need (docs/cluster.md).
# The URI is composed into params.yaml: no credentials in it (they are refused); a server
# behind authentication gets them from MLFLOW_TRACKING_USERNAME/PASSWORD (an env file).
defaults:
  - default
  - _self_

tracking_uri: ${oc.env:SURFGRASP_MLFLOW_URI,http://127.0.0.1:5000}
