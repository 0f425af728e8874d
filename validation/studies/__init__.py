"""Studies: model-vs-FEA comparisons and FEA verification runs on the robot's own parts."""
