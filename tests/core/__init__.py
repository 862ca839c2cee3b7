"""Tests of the physics (core/), without a server."""
