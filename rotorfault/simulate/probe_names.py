"""Probe names: one probe plane (``"disk"``), or two read at once (``"disk+journal"``)."""

from __future__ import annotations

from collections.abc import Sequence

#: Joins two probe names into a two-plane probe (``"disk+journal"``: both planes read at once).
PAIR_SEPARATOR = "+"


def probe_pair(probe: str) -> tuple[str, str] | None:
    """The two probe planes of a two-plane probe name (``"disk+journal"``), else None.

    Examples
    --------
    >>> probe_pair("disk+journal"), probe_pair("disk")
    (('disk', 'journal'), None)
    """
    if not isinstance(probe, str) or PAIR_SEPARATOR not in probe:
        return None
    parts = probe.split(PAIR_SEPARATOR)
    if len(parts) != 2 or not all(parts) or parts[0] == parts[1]:
        raise ValueError(f"probe {probe!r}: a two-plane probe is two different probe names "
                         f"joined by {PAIR_SEPARATOR!r}, e.g. 'disk+journal'")
    return parts[0], parts[1]


def probe_planes(probes: Sequence[str], probe: str | None) -> tuple[str, ...]:
    """The probe planes a name reads among a dataset's ``probes``: ``probe`` itself (default
    the first of ``probes``), or both planes of a two-plane name (:func:`probe_pair`); an
    unknown probe or a malformed pair is refused.

    Examples
    --------
    >>> probe_planes(("disk", "journal"), "disk+journal"), probe_planes(("disk",), None)
    (('disk', 'journal'), ('disk',))
    """
    if probe is None:
        return (probes[0],)
    pair = probe_pair(probe)
    planes = pair if pair is not None else (probe,)
    unknown = [p for p in planes if p not in probes]
    if unknown:
        raise ValueError(f"unknown probe {unknown[0]!r}; valid: {', '.join(probes)}")
    return planes


__all__ = ["PAIR_SEPARATOR", "probe_pair", "probe_planes"]
