"""What every `flipflow` command shares: its user errors, --preset/--set and their validation."""

from __future__ import annotations

import argparse
from typing import Any, Sequence

from flipflow.core.scenario import NUMERIC_FIELDS, Scenario, UnknownPreset, ValidationError, default_preset_name, presets, resolve

from .errors import field_errors

EXIT_BAD_INPUT = 2


class BadInput(ValueError):
    """A user error: printed as one line, exit code 2."""


def validation_message(exc: ValidationError) -> str:
    """'field: reason' for every error of a pydantic validation."""
    return "; ".join(f"{e['field']}: {e['reason']}" for e in field_errors(exc))


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise BadInput(f"--set expects FIELD=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if key in NUMERIC_FIELDS:
            try:
                out[key] = float(value)
            except ValueError:
                raise BadInput(f"{key}: {value!r} is not a number") from None
        else:
            out[key] = value.strip()
    return out


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    try:
        return resolve(args.preset, parse_overrides(args.set or []))
    except UnknownPreset:
        raise BadInput(f"preset: unknown {args.preset!r}; one of {', '.join(presets())}") from None
    except ValidationError as exc:
        raise BadInput(validation_message(exc)) from None


def add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default=None, help=f"preset name (default {default_preset_name()})")
    p.add_argument("--set", action="append", metavar="FIELD=VALUE", help="override a scenario field")
