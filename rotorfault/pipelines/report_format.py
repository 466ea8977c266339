"""Shared pieces of the run report: checking the metrics mapping (keys, kinds, SNR keys)
and formatting numbers and HTML tables."""

from __future__ import annotations

import html
import math
from collections.abc import Mapping
from numbers import Real

import numpy as np

_KIND_NAMES = {str: "a string", list: "a list", int: "an integer", dict: "a mapping",
               Real: "a number"}
_CLEAN = ("clean", "inf", "+inf", "none")


def _fail_missing(where: str, key: str) -> None:
    raise ValueError(f"{where} is missing key {key!r}")


def _check_kind(where: str, value, kind) -> None:
    ok = (isinstance(value, Real) and not isinstance(value, bool) if kind is Real
          else isinstance(value, int | np.integer) and not isinstance(value, bool)
          if kind is int
          else isinstance(value, list | tuple) if kind is list
          else isinstance(value, Mapping) if kind is dict
          else isinstance(value, kind))
    if not ok:
        raise ValueError(f"{where} must be {_KIND_NAMES[kind]}, got {value!r:.60}")


def _require(where: str, mapping: Mapping, spec) -> None:
    """Check that ``mapping`` has every key of ``spec`` (a dict key -> kind, or a tuple)."""
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{where} must be a mapping, got {type(mapping).__name__}")
    for key in spec:
        if key not in mapping:
            _fail_missing(where, key)
        if isinstance(spec, dict):
            _check_kind(f"{where}[{key!r}]", mapping[key], spec[key])


def _snr_position(where: str, key) -> float:
    """The SNR in dB of a ``by_snr`` key, ``inf`` for clean records."""
    text = str(key).strip().lower()
    if text in _CLEAN:
        return math.inf
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{where} has SNR key {key!r}; keys must be numbers in dB or "
                         f"'clean'") from None
    if not math.isfinite(value):
        raise ValueError(f"{where} has SNR key {key!r}; keys must be finite or 'clean'")
    return value


def _snr_value(where: str, value) -> float:
    if isinstance(value, Mapping):  # tolerate {"n": .., "exact_match": ..} rows
        if "exact_match" not in value:
            _fail_missing(where, "exact_match")
        value = value["exact_match"]
    _check_kind(where, value, Real)
    return float(value)


def _esc(value) -> str:
    return html.escape(str(value), quote=True)


def _num(value, digits: int = 3) -> str:
    """A score to ``digits`` decimals; missing or NaN as an en dash."""
    if value is None or isinstance(value, bool):
        return "&ndash;"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return _esc(value)
    return "&ndash;" if not math.isfinite(x) else f"{x:.{digits}f}"


def _int(value) -> str:
    if value is None:
        return "&ndash;"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return _esc(value)
    return f"{int(round(x)):,}" if math.isfinite(x) else "&ndash;"


def _table(head: list[str], rows: list[list[str]], groups: list[tuple[str, int]] | None = None,
           seps=(), left=()) -> str:
    """An HTML table of already formatted cells; ``groups`` adds a first header row of
    ``(title, colspan)`` cells, ``seps`` are the column indices that start a group and
    ``left`` those aligned left (the first column always is)."""

    def cls(j):
        names = [n for n, on in (("sep", j in seps), ("l", j in left)) if on]
        return f' class="{" ".join(names)}"' if names else ""

    out = ["<table>", "<thead>"]
    if groups:
        out.append("<tr>" + "".join(
            f'<th class="group" colspan="{span}">{title}</th>' if title
            else f'<th colspan="{span}"></th>' for title, span in groups) + "</tr>")
    out.append("<tr>" + "".join(f"<th{cls(j)}>{h}</th>" for j, h in enumerate(head)) + "</tr>")
    out.append("</thead><tbody>")
    for row in rows:
        out.append("<tr>" + "".join(f"<td{cls(j)}>{c}</td>" for j, c in enumerate(row))
                   + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _ordered(names, first) -> list[str]:
    """``names`` with those in ``first`` leading, in that order, the rest sorted."""
    names = {str(n) for n in names}
    return [n for n in first if n in names] + sorted(names - set(first))


def _medium_name(name: str) -> str:
    return "fluid (immersed)" if name == "fluid" else name


def _note(text: str) -> str:
    return f'<p class="note">{text}</p>'
