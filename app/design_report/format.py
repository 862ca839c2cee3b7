"""How the design report prints numbers and HTML pieces, in the display units the designer chose.

The numbers print as the dashboard prints them (static/js/lib/units.js): `fmt_num` is its fmtNum
(up to `sig` significant digits, an exponent beyond 1e6 and below 1e-3), displacements 3 decimals in
mm, 1 in µm, φ as 3-digit exponent; key figures as the verdict row shows them (static/js/ui/kpis.js).
"""

from __future__ import annotations

import re
from html import escape
from typing import Any, Iterable

from flipflow.core.presentation import (AMPLITUDE_FACTOR, DOF_SYMBOL as DOF_LABEL, DOFS, UNIT_LABELS, UNIT_SHORT,  # noqa: F401
                                        DISPLAY_DECIMALS, dof_unit, factor)

LENGTH_UNIT = dof_unit("x1")  # the API's length unit (mm): the length toggle converts from it


def js_number(v: float) -> str:
    """A float as JavaScript's String(Number) prints it (no trailing .0)."""
    if v == int(v) and abs(v) < 1e21:
        return str(int(v))
    return repr(v)


def fmt_exp(v: float, digits: int = 3) -> str:
    """JavaScript's v.toExponential(digits) without '+' and leading exponent zeros."""
    if v == 0:
        return "0"
    text = f"{v:.{digits}e}".replace("e+", "e")
    return re.sub(r"e(-?)0*(\d)", r"e\1\2", text)


def fmt_num(v: float | None, sig: int = 5) -> str:
    """The dashboard's fmtNum: up to `sig` significant digits, exponent for |v| >= 1e6 or < 1e-3."""
    if v is None:
        return "—"
    if v == 0:
        return "0"
    rounded = float(f"{v:.{sig}g}")
    if abs(v) >= 1e6 or abs(v) < 1e-3:
        return re.sub(r"\.?0+e", "e", fmt_exp(rounded, max(0, sig - 1)))
    return js_number(rounded)


class Units:
    """The display units: len mm|um, freq Hz|rpm, amp 0pk|pp (the dashboard's toggles)."""

    def __init__(self, units: dict[str, str]):
        self.len, self.freq, self.amp = units["len"], units["freq"], units["amp"]

    @property
    def len_factor(self) -> float:
        return factor(LENGTH_UNIT, self.len)

    @property
    def len_label(self) -> str:
        return UNIT_LABELS[self.len]

    @property
    def freq_label(self) -> str:
        return UNIT_LABELS[self.freq]

    @property
    def amp_short(self) -> str:
        return UNIT_SHORT[self.amp]

    @staticmethod
    def is_length(dof: str) -> bool:
        """A DOF in the API's length unit follows the length toggle; φ (rad) does not (core.presentation)."""
        return dof_unit(dof) == LENGTH_UNIT

    def disp_unit(self, dof: str) -> str:
        return self.len_label if self.is_length(dof) else dof_unit(dof)

    def disp(self, dof: str, v_api: float) -> float:
        """A displacement from the API (a length in mm, φ in rad) in the display unit."""
        return v_api * self.len_factor if self.is_length(dof) else v_api

    def ampl(self, dof: str, v_api: float) -> float:
        """A 0-peak amplitude from the API in the display unit and convention."""
        return self.disp(dof, v_api) * AMPLITUDE_FACTOR[self.amp]

    def fmt_disp(self, dof: str, v: float | None) -> str:
        if v is None:
            return "—"
        if not self.is_length(dof):
            return fmt_exp(v, 3)
        return f"{v:.{DISPLAY_DECIMALS[self.len]}f}"

    def freq_of(self, f_hz: float) -> float:
        return f_hz * factor("Hz", self.freq)

    def fmt_freq(self, f_hz: float | None) -> str:
        if f_hz is None:
            return "—"
        v = self.freq_of(f_hz)
        return f"{v:.{DISPLAY_DECIMALS[self.freq]}f}"

    def describe(self) -> str:
        return (f"lengths in {self.len_label}, frequencies in {self.freq_label}, "
                f"amplitudes {'peak-to-peak' if self.amp == 'pp' else '0-peak'}")

    def figure_units(self) -> dict[str, str]:
        """The unit choices of app/figures/build.py."""
        return {"len": self.len, "freq": self.freq, "amp": self.amp, "time": "s"}


def kpi_shown(kpi: dict[str, Any], api_unit: str, name: str, u: Units) -> tuple[str, float]:
    """(unit, factor) a key figure is shown in: ratios in %, lengths in the length unit (kpis.js shownUnit)."""
    if api_unit == "-" and name != "machine_index":
        return "%", 100.0
    if api_unit == "mm":
        return u.len_label, u.len_factor
    return ("" if api_unit == "-" else api_unit), 1.0


def kpi_value_text(value: float, factor: float) -> str:
    """The verdict row's value: Number((v·f).toPrecision(4)) printed by fmtNum(·, 4)."""
    return fmt_num(float(f"{value * factor:.4g}"), 4)


def band_text(band: list[float | None], factor: float) -> str:
    lo, hi = band
    if lo is None:
        return "—" if hi is None else f"≤ {fmt_num(hi * factor, 4)}"
    if hi is None:
        return f"≥ {fmt_num(lo * factor, 4)}"
    return f"{fmt_num(lo * factor, 4)} – {fmt_num(hi * factor, 4)}"


def percent(v: float | None, digits: int = 1) -> str:
    return "—" if v is None else f"{100 * v:+.{digits}f} %"


def table(caption: str, head: Iterable[str], rows: Iterable[Iterable[Any]], cls: str = "") -> str:
    """An HTML table; cells are text (escaped) or ("html", markup) or (text, {attr: value})."""
    def cell(tag: str, c: Any) -> str:
        if isinstance(c, tuple) and c and c[0] == "html":
            return f"<{tag}>{c[1]}</{tag}>"
        if isinstance(c, tuple):
            attrs = "".join(f' {k}="{escape(str(v))}"' for k, v in c[1].items())
            return f"<{tag}{attrs}>{escape(str(c[0]))}</{tag}>"
        return f"<{tag}>{escape(str(c))}</{tag}>"
    body = "".join("<tr>" + "".join(cell("td", c) for c in row) + "</tr>" for row in rows)
    return (f'<table class="{cls}"><caption>{escape(caption)}</caption><thead><tr>'
            + "".join(cell("th", h) for h in head) + f"</tr></thead><tbody>{body}</tbody></table>")


def section(sid: str, title: str, *parts: str) -> str:
    return f'<section id="{sid}" data-section="{sid}"><h2>{escape(title)}</h2>' + "".join(parts) + "</section>"


def para(text: str) -> str:
    return f"<p>{escape(text)}</p>"


def bullet_list(items: Iterable[str]) -> str:
    items = list(items)
    return "<ul>" + "".join(f"<li>{escape(i)}</li>" for i in items) + "</ul>" if items else ""
