"""``walkassist explore``: the design space in the browser (docs/explore.md).

:mod:`.catalogue` reads the folders named on the command line, :mod:`.explorer` computes what the
page shows (no web code), :mod:`.server` serves the page and a JSON API over it. Only
:mod:`.server` needs the optional web dependencies (the ``[explore]`` extra), so this package
imports it only when asked.
"""

from .catalogue import Catalogue, build_catalogue, check_design_name
from .explorer import Explorer, PageDesign

__all__ = ["Catalogue", "Explorer", "PageDesign", "build_catalogue", "check_design_name"]
