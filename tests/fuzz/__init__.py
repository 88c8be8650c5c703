"""Fuzz targets, one per parser of user input (docs: README, `make soak`)."""
