"""Tests of the 3D view."""
