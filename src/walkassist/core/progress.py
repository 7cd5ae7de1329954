"""Progress of long runs, written one way everywhere: a tqdm bar on a terminal, plain lines on any
other stream (a log file gets readable lines, not one long line of carriage returns), nothing when
quiet."""

from __future__ import annotations

from typing import Literal, TextIO

from tqdm import tqdm

from ..errors import InputError

#: ``"auto"``: a bar on a terminal, lines otherwise.
ProgressMode = Literal["auto", "bar", "log", "quiet"]
PROGRESS_MODES = ("auto", "bar", "log", "quiet")


def _isatty(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class Progress:
    """Progress over ``total`` units of work, with messages between them.

    Parameters
    ----------
    mode : {"auto", "bar", "log", "quiet"}
    total : int
    stream : text stream
    unit : str
        What is counted (``"stage"``, ``"task"``).
    done : int
        Units already finished (a resumed run).
    """

    def __init__(self, mode: ProgressMode, total: int, stream: TextIO, unit: str, done: int = 0):
        if mode not in PROGRESS_MODES:
            raise InputError("progress", mode, '"auto", "bar", "log" or "quiet"')
        if mode == "auto":
            mode = "bar" if _isatty(stream) else "log"
        self.mode, self.total, self.stream, self.unit, self.done = mode, total, stream, unit, done
        self.bar = None
        if mode == "bar":
            self.bar = tqdm(total=total, initial=done, file=stream, unit=unit, dynamic_ncols=True, mininterval=1.0,
                            bar_format="{desc} {bar} {n_fmt}/{total_fmt} " + unit + "s [{elapsed}]")

    def describe(self, text: str) -> None:
        """What runs now: the bar's description, or a line."""
        if self.bar is not None:
            self.bar.set_description_str(text)
        elif self.mode == "log":
            self.message(text)

    def message(self, text: str) -> None:
        """A line above the bar (or a line in a log), none when quiet."""
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        elif self.mode == "log":
            print(text, file=self.stream, flush=True)

    def advance(self, text: str | None = None) -> None:
        """One unit finished, with an optional line saying so."""
        self.done += 1
        if text is not None:
            self.message(text)
        if self.bar is not None:
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
