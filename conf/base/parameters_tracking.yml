# Every kedro run that trains, searches or evaluates is an MLflow run (depth-denoise runs lists them).
tracking:
  enabled: true
  uri: null  # null: the project's own store, data/09_tracking/mlflow.db (mlflow ui --backend-store-uri
             # sqlite:///data/09_tracking/mlflow.db); a team's server: http://host:5000 (or a database URL)
  experiment: depth_denoise
