"""The jobs that run in threads: design-space studies and calibrations."""
