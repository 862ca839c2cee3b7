"""Tests of the flipflow command."""
