"""Recordings from the machine: processed over HTTP, shown in display units."""
