"""walkassist: simulation-based design of passive walking-assistance devices.

Layers: core -> model -> device -> gait -> optimize -> report -> study -> cli (docs/architecture.md).
"""

from importlib.metadata import PackageNotFoundError, version

from .model import ContactParameters, HumanModel, PointForce

try:
    __version__ = version("walkassist")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["ContactParameters", "HumanModel", "PointForce", "__version__", "codesign"]


def __getattr__(name: str):
    """``walkassist.codesign`` (:func:`walkassist.study.codesign`), imported on first use so that
    ``import walkassist`` stays light."""
    if name == "codesign":
        from .study.codesign import codesign
        return codesign
    raise AttributeError(f"module 'walkassist' has no attribute {name!r}")
