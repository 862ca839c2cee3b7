"""Waiting on conditions instead of fixed sleeps or timed asserts."""

from __future__ import annotations

import time
from typing import Callable, TypeVar

T = TypeVar("T")


def wait_until(predicate: Callable[[], T], timeout: float = 20.0, interval: float = 0.05,
               what: str = "the condition") -> T:
    """Poll predicate() every `interval` seconds until it returns a truthy value, and return that value;
    AssertionError naming `what` (and the last value) after `timeout` seconds."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"{what} did not hold within {timeout:g} s (last value: {value!r})")
        time.sleep(interval)
