"""Tests of the HTTP API, its limits and its security."""
