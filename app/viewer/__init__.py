"""The 3D view: viser's server and pages, and the scene as pure numpy."""
