"""How speeds and changes of Eq. 2 are written in keys, labels, messages and folder names."""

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


def reduction_words(reduction_pct: float, digits: int = 1) -> str:
    """A change of Eq. 2 in words: ``"1.0 % less"`` for a reduction, ``"adds 1.0 %"`` for an
    increase (a negative reduction), ``"unchanged (0.0 %)"`` when it rounds to zero."""
    rounded = round(float(reduction_pct), digits) + 0.0
    if rounded > 0.0:
        return f"{rounded:.{digits}f} % less"
    if rounded < 0.0:
        return f"adds {-rounded:.{digits}f} %"
    return f"unchanged ({0.0:.{digits}f} %)"


def change_label(reduction_pct: float, digits: int = 1) -> str:
    """A change of Eq. 2 as a signed percentage of the baseline: ``"-1.0 %"`` for a 1 % reduction,
    ``"+1.0 %"`` for an increase (bar labels)."""
    return f"{-round(float(reduction_pct), digits) + 0.0:+.{digits}f} %"
