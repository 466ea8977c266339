"""Fault labels, class ids and their physical thresholds."""

from __future__ import annotations

#: Fault labels, in class-id bit order.
FAULT_LABELS = ("unbalance", "crack", "rub", "looseness")
#: All labels of a record: the four faults and the medium.
LABELS = (*FAULT_LABELS, "fluid")
#: Probe planes of preset records (channels ``<probe>_x``, ``<probe>_y``); a machine's
#: probes are named in its description.
PRESET_PROBES = ("disk", "journal")
#: Number of label combinations (16 fault combinations x dry/immersed).
N_CLASSES = 2 ** len(LABELS)


def class_id(labels: dict[str, int | bool]) -> int:
    """Integer id of a label combination: bit ``k`` is ``LABELS[k]``.

    Examples
    --------
    >>> class_id({"unbalance": 1, "crack": 0, "rub": 1, "looseness": 0, "fluid": 1})
    21
    """
    missing = [n for n in LABELS if n not in labels]
    if missing:
        raise ValueError(f"labels lack {', '.join(missing)}")
    return sum(int(bool(labels[name])) << k for k, name in enumerate(LABELS))


def labels_of(cid: int) -> dict[str, int]:
    """Label combination of a class id (inverse of :func:`class_id`).

    Examples
    --------
    >>> labels_of(21)
    {'unbalance': 1, 'crack': 0, 'rub': 1, 'looseness': 0, 'fluid': 1}
    """
    if not 0 <= int(cid) < N_CLASSES:
        raise ValueError(f"class id {cid} outside 0..{N_CLASSES - 1}")
    return {name: (int(cid) >> k) & 1 for k, name in enumerate(LABELS)}


def class_name(cid: int) -> str:
    """Readable name: faults joined by ``+`` (``healthy`` if none), ``/fluid`` or ``/dry``.

    Examples
    --------
    >>> class_name(0), class_name(21)
    ('healthy/dry', 'unbalance+rub/fluid')
    """
    lab = labels_of(cid)
    faults = [n for n in FAULT_LABELS if lab[n]]
    return ("+".join(faults) or "healthy") + ("/fluid" if lab["fluid"] else "/dry")
