"""How speeds are written in summary keys, labels and folder names (shared by study and report)."""

from __future__ import annotations


def speed_label(speed: float) -> str:
    """Two-decimal label of a speed in m/s (``1.3 -> "1.30"``, ``1 -> "1.00"``), more digits if needed
    (``1.255 -> "1.255"``): folder and file names, stage labels and the keys of ``summary.json``."""
    speed = float(speed)
    return f"{speed:.2f}" if round(speed, 2) == speed else f"{speed:g}"


def speed_key(speed: float) -> str:
    """Key of a speed in ``summary.json``, ``transfer.json`` and the findings: :func:`speed_label`
    (``1.3 -> "1.30"``), the same text as the folder ``gait_1.30``."""
    return speed_label(speed)
