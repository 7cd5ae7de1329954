"""The user's interfaces: the ``walkassist`` command line (:mod:`.commands`), a thin layer over the
Python API, and the pages it serves."""

from .commands import cli, main

__all__ = ["cli", "main"]
