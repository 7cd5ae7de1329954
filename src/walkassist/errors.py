"""Exceptions raised by walkassist.

User mistakes raise :class:`InputError` (the CLI turns it into one line and exit status 2);
optimizer failures raise :class:`SolverError` and NaN or inf in computed arrays
:class:`NumericalError` (both exit status 1). None of them is ever written as a result.
"""

from __future__ import annotations


class WalkassistError(Exception):
    """Base class of every error walkassist raises on purpose."""


class InputError(WalkassistError, ValueError):
    """Invalid user input: names the field, the value given and what is allowed."""

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {_short(value)} is invalid: {allowed}")

    def __reduce__(self):  # picklable across worker processes
        return (type(self), (self.field, self.value, self.allowed))


class SolverError(WalkassistError, RuntimeError):
    """An optimization did not converge; carries the solver's status and a hint."""

    def __init__(self, what: str, status: str, hint: str = ""):
        self.what = what
        self.status = status
        self.hint = hint
        message = f"{what} failed: solver status {status!r}"
        if hint:
            message += f" ({hint})"
        super().__init__(message)

    def __reduce__(self):  # picklable across worker processes
        return (type(self), (self.what, self.status, self.hint))


class NumericalError(WalkassistError, ArithmeticError):
    """A NaN or inf appeared in computed numbers: names the place, the first offending entry and its value.

    Parameters
    ----------
    where : str
        The place: a stage, a file, a function.
    entry : str
        The first offending entry: array or file, column, row (and time, when known).
    value : float
        The non-finite value found there.
    """

    def __init__(self, where: str, entry: str, value: float):
        self.where = where
        self.entry = entry
        self.value = value
        super().__init__(f"{where}: non-finite value in {entry}: {value!r}")

    def __reduce__(self):  # picklable across worker processes
        return (type(self), (self.where, self.entry, self.value))


def _short(value: object, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
