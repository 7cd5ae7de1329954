"""What the folders named on the ``walkassist explore`` command line hold: gaits, designs, landscapes.

The explorer reads nothing else. Every folder is read once, when the command starts, and every
gait and design gets an id; requests from the page name gaits and designs by these ids, never by
path, so no request can reach another file. The one folder written to is the designs folder
(``--designs``), and only as ``DESIGNS/NAME`` with a validated ``NAME`` (:func:`check_design_name`).

A folder on the command line is one of

* a **study folder** (``walkassist reproduce --out DIR``, docs/outputs.md): its ``gait_<v>/``
  gaits, the normative adult's ``normative_gaits/gait_<v>/``, the designs of ``placement/``,
  ``stiffness/``, ``normative_placement/`` and ``normative_stiffness/``, and the stored step-1
  landscapes ``landscape/`` and ``normative_landscape/``;
* a **gait folder** (``gait.json``: ``walkassist gait``, ``walkassist track``, a lab gait);
* a **placement folder** (``placement.json``, with ``stiffness.json`` beside it for a design whose
  free length is in metres, as the explorer saves them).

For every (body, speed) of the gaits that has no normative gait folder, the normative adult's gait
(:func:`walkassist.gait.normative`, the package's Bovi et al. 2011 data) is added, so that a
design can always be tried on the average adult (the transfer of docs/device.md).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

from ...errors import InputError
from ...gait import Gait, normative
from ...gait.data.reference import speed_range
from ...optimize import load_placement, load_stiffness
from ...study.pipeline import LANDSCAPE_FILE

#: Name of a saved design: one path component of letters, digits, ``.``, ``_``, ``-``, not starting with a dot.
DESIGN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")
#: The free-length variants of an explorer design (docs/explore.md).
FREE_LENGTH_MODES = ("d_s", "metres")
_STUDY_GAIT = re.compile(r"gait_(\d+\.\d\d)")


@dataclass
class GaitEntry:
    """One gait the page can show.

    Attributes
    ----------
    id : str
        What requests name it by.
    label : str
        Shown in the page.
    gait : Gait
    folder : Path or None
        The gait folder it was read from (``walkassist evaluate --gait``); None for a normative
        gait computed from the package's data.
    landscape : Path or None
        A stored step-1 landscape (``landscape.json``) of this gait.
    """

    id: str
    label: str
    gait: Gait
    folder: Path | None
    landscape: Path | None = None

    def as_dict(self) -> dict:
        model = self.gait.model
        return {"id": self.id, "label": self.label, "speed_m_s": float(self.gait.speed), "source": self.gait.source,
                "height_m": model.height, "mass_kg": model.mass, "folder": None if self.folder is None else
                str(self.folder), "stored_landscape": self.landscape is not None}


@dataclass
class DesignEntry:
    """One design the page can load.

    Attributes
    ----------
    id : str
    label : str
    folder : Path
        The placement folder (``placement.json``), or the folder of ``stiffness.json``.
    kind : str
        ``"placement"`` (the step-1 record, free length as ``d_s``), ``"speed_specific"`` or
        ``"general"`` (a step-2 design of ``stiffness.json``), or ``"saved"`` (a design saved by the
        explorer: ``placement.json``, and ``stiffness.json`` when its free length is in metres).
    """

    id: str
    label: str
    folder: Path
    kind: str

    def as_dict(self) -> dict:
        return {"id": self.id, "label": self.label, "kind": self.kind}


@dataclass
class Catalogue:
    """The gaits and designs of the folders named on the command line.

    Attributes
    ----------
    gaits : list of GaitEntry
    designs : list of DesignEntry
        Designs found in the named folders (the saved ones are listed by :meth:`saved_designs`).
    designs_folder : Path
        Where designs are saved (created on the first save).
    step1_stiffness : float or None
        The step-1 stiffness of the first study's placement, N/m (the landscape's default).
    """

    gaits: list = field(default_factory=list)
    designs: list = field(default_factory=list)
    designs_folder: Path = Path("walkassist-designs")
    step1_stiffness: float | None = None

    def gait(self, gait_id) -> GaitEntry:
        """The gait of id ``gait_id``, else :class:`InputError` listing the ids."""
        for entry in self.gaits:
            if entry.id == gait_id:
                return entry
        raise InputError("gait", gait_id, f"one of the gaits of this page ({', '.join(e.id for e in self.gaits)})")

    def design(self, design_id) -> DesignEntry:
        """The design of id ``design_id`` (a named folder's or a saved one), else :class:`InputError`."""
        entries = self.designs + self.saved_designs()
        for entry in entries:
            if entry.id == design_id:
                return entry
        raise InputError("design", design_id, "one of the designs listed in the page "
                         f"({', '.join(e.id for e in entries) or 'none'})")

    def saved_designs(self) -> list[DesignEntry]:
        """The designs in the designs folder: every ``NAME/placement.json`` with a valid ``NAME``."""
        folder = self.designs_folder
        if not folder.is_dir():
            return []
        return [DesignEntry(f"saved:{p.name}", f"saved: {p.name}", p, "saved") for p in sorted(folder.iterdir())
                if DESIGN_NAME.fullmatch(p.name) and (p / "placement.json").is_file()]

    def as_dict(self) -> dict:
        return {"gaits": [e.as_dict() for e in self.gaits],
                "designs": [e.as_dict() for e in self.designs + self.saved_designs()],
                "designs_folder": str(self.designs_folder), "step1_stiffness_N_per_m": self.step1_stiffness}


def check_design_name(name) -> str:
    """A saved design's folder name: one path component (no ``/``, ``..`` or leading dot), else :class:`InputError`."""
    if not isinstance(name, str) or not DESIGN_NAME.fullmatch(name) or ".." in name:
        raise InputError("name", name, "1-64 letters, digits, '.', '_' or '-', starting with a letter or digit "
                         "(a folder name inside the designs folder; no '/', '..' or absolute path)")
    return name


def build_catalogue(folders, designs_folder) -> Catalogue:
    """Read the folders named on the command line (module Notes).

    Parameters
    ----------
    folders : sequence of path-like
        Study folders, gait folders and placement folders, at least one gait among them.
    designs_folder : path-like
        Where the page saves designs (need not exist).

    Raises
    ------
    InputError
        For a folder that is none of the three kinds, a gait or design file that does not load
        (the loaders' messages), or no gait at all.
    """
    catalogue = Catalogue(designs_folder=Path(designs_folder))
    for index, folder in enumerate(folders):
        folder = Path(folder)
        if not folder.is_dir():
            raise InputError("RUN", str(folder), "an existing folder")
        if (folder / "gait.json").is_file():
            _add_gait(catalogue, folder, f"{folder.name}: {{}}")
        elif _study_gait_folders(folder):
            _add_study(catalogue, folder, index)
        elif (folder / "placement.json").is_file():
            _add_design_folder(catalogue, folder, f"f{index}")
        else:
            raise InputError("RUN", str(folder), "a study folder (`walkassist reproduce --out`), a gait folder "
                             "(gait.json) or a placement folder (placement.json)")
    if not catalogue.gaits:
        raise InputError("RUN", [str(f) for f in folders], "at least one gait: a study folder or a gait folder")
    _add_normative(catalogue)
    return catalogue


def _describe(gait: Gait) -> str:
    return f"{gait.speed:.2f} m/s, {gait.source}, {gait.model.height:.2f} m {gait.model.mass:.0f} kg"


def _add_gait(catalogue: Catalogue, folder: Path, label: str, landscape: Path | None = None) -> GaitEntry:
    gait = Gait.load(folder)
    entry = GaitEntry(f"g{len(catalogue.gaits)}", label.format(_describe(gait)), gait, folder, landscape)
    catalogue.gaits.append(entry)
    return entry


def _study_gait_folders(folder: Path) -> list[Path]:
    return sorted((p for p in folder.iterdir() if _STUDY_GAIT.fullmatch(p.name) and (p / "gait.json").is_file()),
                  key=lambda p: float(p.name[5:]))


def _stored_landscape(folder: Path) -> tuple[float, Path] | None:
    """``(speed, path)`` of a study's ``landscape.json`` when it is there and names its speed."""
    path = folder / LANDSCAPE_FILE
    if not path.is_file():
        return None
    try:
        speed = json.loads(path.read_text(encoding="utf-8"))["speed_m_s"]
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        return None  # not a landscape the explorer can use: it computes one instead
    return (float(speed), path) if isinstance(speed, (int, float)) else None


def _add_study(catalogue: Catalogue, folder: Path, index: int) -> None:
    name = folder.name
    for sub, label, landscape_folder in (("", "{name}: {{}}", "landscape"),
                                         ("normative_gaits", "{name}: normative adult, {{}}", "normative_landscape")):
        landscape = _stored_landscape(folder / landscape_folder)
        gaits = _study_gait_folders(folder / sub) if (folder / sub).is_dir() else []
        for gait_folder in gaits:
            stored = landscape[1] if landscape and f"gait_{landscape[0]:.2f}" == gait_folder.name else None
            _add_gait(catalogue, gait_folder, label.format(name=name), stored)
    for sub, title in (("placement", "step 1"), ("normative_placement", "step 1 on the normative adult")):
        if (folder / sub / "placement.json").is_file():
            placement = load_placement(folder / sub)
            if catalogue.step1_stiffness is None and sub == "placement":
                catalogue.step1_stiffness = float(placement.stiffness)
            catalogue.designs.append(DesignEntry(f"s{index}:{sub}", f"{name}: {title} (d_s)", folder / sub,
                                                 "placement"))
    for sub, title in (("stiffness", "step 2"), ("normative_stiffness", "step 2 on the normative adult")):
        if (folder / sub / "stiffness.json").is_file():
            load_stiffness(folder / sub)
            catalogue.designs.append(DesignEntry(f"s{index}:{sub}:speed_specific",
                                                 f"{name}: {title}, speed-specific at the gait's speed (d_s)",
                                                 folder / sub, "speed_specific"))
            catalogue.designs.append(DesignEntry(f"s{index}:{sub}:general", f"{name}: {title}, general (m)",
                                                 folder / sub, "general"))


def _add_design_folder(catalogue: Catalogue, folder: Path, prefix: str) -> None:
    load_placement(folder)
    kind = "saved" if (folder / "stiffness.json").is_file() else "placement"
    if kind == "saved":
        load_stiffness(folder)
    catalogue.designs.append(DesignEntry(f"{prefix}:design", f"{folder.name} ({'m' if kind == 'saved' else 'd_s'})",
                                         folder, kind))


def _add_normative(catalogue: Catalogue) -> None:
    """The normative adult at every (body, speed) of the gaits that has no normative gait yet."""
    have = {(json.dumps(e.gait.model.to_dict(), sort_keys=True), round(float(e.gait.speed), 6))
            for e in catalogue.gaits if e.gait.source == "normative"}
    for entry in list(catalogue.gaits):
        model, speed = entry.gait.model, float(entry.gait.speed)
        key = (json.dumps(model.to_dict(), sort_keys=True), round(speed, 6))
        low, high = speed_range(model.height)
        if key in have or not low <= speed <= high:
            continue
        have.add(key)
        gait = normative(model, speed)
        catalogue.gaits.append(GaitEntry(f"g{len(catalogue.gaits)}", f"normative adult (Bovi et al. 2011), "
                                         f"{_describe(gait)}", gait, None))


__all__ = ["Catalogue", "DESIGN_NAME", "DesignEntry", "FREE_LENGTH_MODES", "GaitEntry", "build_catalogue",
           "check_design_name"]
