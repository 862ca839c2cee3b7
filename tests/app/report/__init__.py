"""Tests of the validation report, the design report and the figures."""
