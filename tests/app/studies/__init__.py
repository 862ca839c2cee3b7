"""Tests of design-space studies, calibrations and measurements over HTTP."""
