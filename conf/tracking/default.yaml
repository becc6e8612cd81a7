mlflow: true
# "" -> sqlite database mlflow.db at the project root (absolute path). MLFLOW_TRACKING_URI wins.
tracking_uri: ""
experiment: surfgrasp
rerun: true
