"""OpenSim ``ExternalLoads`` files: which ground-reaction columns act on which body.

One ``ExternalForce`` per foot, named ``right``/``left``, applied to ``foot_r``/``foot_l``, with
force, point and torque all expressed in ground and read from the data file (``grf.mot``) columns
``ground_force_{s}_vx/vy/vz`` (N), ``ground_force_{s}_px/py/pz`` (m) and
``ground_torque_{s}_x/y/z`` (N m), ``s`` in ``r``, ``l`` (OpenSim's usual naming).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path, PureWindowsPath

from ..errors import InputError

SIDES = {"r": ("right", "foot_r"), "l": ("left", "foot_l")}


@dataclass(frozen=True)
class ExternalForceSpec:
    """One ``ExternalForce`` of an ExternalLoads file (identifiers are column-name prefixes)."""

    name: str
    applied_to_body: str
    force_expressed_in_body: str
    point_expressed_in_body: str
    force_identifier: str
    point_identifier: str
    torque_identifier: str


def grf_labels(side: str) -> list[str]:
    """The 9 data-file columns of one foot: force (N), point (m), torque (N m), each x, y, z."""
    return ([f"ground_force_{side}_v{a}" for a in "xyz"] + [f"ground_force_{side}_p{a}" for a in "xyz"]
            + [f"ground_torque_{side}_{a}" for a in "xyz"])


def write_external_loads(path, datafile: str = "grf.mot") -> None:
    """Write the ExternalLoads XML for both feet (see the module docstring).

    Parameters
    ----------
    path : str or path-like
        Output file, conventionally ``external_loads.xml``.
    datafile : str
        The ground-reaction data file, relative to the XML file's folder.
    """
    doc = ET.Element("OpenSimDocument", Version="40000")
    loads = ET.SubElement(doc, "ExternalLoads", name="externalloads")
    objects = ET.SubElement(loads, "objects")
    for side, (name, body) in SIDES.items():
        ef = ET.SubElement(objects, "ExternalForce", name=name)
        for tag, text in (("applied_to_body", body), ("force_expressed_in_body", "ground"),
                          ("point_expressed_in_body", "ground"),
                          ("force_identifier", f"ground_force_{side}_v"),
                          ("point_identifier", f"ground_force_{side}_p"),
                          ("torque_identifier", f"ground_torque_{side}_")):
            ET.SubElement(ef, tag).text = text
    ET.SubElement(loads, "groups")
    ET.SubElement(loads, "datafile").text = datafile
    # Kinematics for transforming ground points are not filtered (values are exact samples).
    ET.SubElement(loads, "lowpass_cutoff_frequency_for_load_kinematics").text = "-1"
    ET.indent(doc, space="\t")
    ET.ElementTree(doc).write(os.fspath(path), encoding="UTF-8", xml_declaration=True)


def read_xml_root(path, expected: str) -> ET.Element:
    """The root element of an XML file (an OpenSim document).

    Parameters
    ----------
    path : str or path-like
    expected : str
        What the file should be, for the message when it is missing.

    Raises
    ------
    InputError
        Missing file, or XML that does not parse (naming the line and column).
    """
    name = os.fspath(path)
    if not Path(name).is_file():
        raise InputError(name, "missing file", expected)
    try:
        return ET.parse(name).getroot()
    except ET.ParseError as err:
        line, column = err.position
        raise InputError(f"{name} line {line}, column {column + 1}", str(err), "well-formed XML") from None


def read_external_loads(path) -> tuple[str, list[ExternalForceSpec]]:
    """Read and validate an ExternalLoads XML file.

    Returns
    -------
    datafile : str
        The data file named in ``<datafile>`` (relative paths are relative to the XML's folder).
    forces : list of ExternalForceSpec

    Raises
    ------
    InputError
        Missing or unparsable file (with line and column), no ``ExternalLoads`` element, no
        ``ExternalForce``, an ExternalForce without a body or a force identifier, or no datafile.
    """
    name = os.fspath(path)
    root = read_xml_root(name, "an existing OpenSim ExternalLoads .xml file")
    loads = root if root.tag == "ExternalLoads" else root.find("ExternalLoads")
    if loads is None:
        raise InputError(name, f"root element <{root.tag}>", "an <ExternalLoads> element")
    forces = []
    for ef in loads.iter("ExternalForce"):
        fields = {tag: (ef.findtext(tag) or "").strip() for tag in (
            "applied_to_body", "force_expressed_in_body", "point_expressed_in_body",
            "force_identifier", "point_identifier", "torque_identifier")}
        for tag in ("applied_to_body", "force_identifier"):
            if not fields[tag]:
                raise InputError(f"{name}: ExternalForce {ef.get('name')!r}", f"no <{tag}>", f"a non-empty <{tag}>")
        fields["force_expressed_in_body"] = fields["force_expressed_in_body"] or "ground"
        fields["point_expressed_in_body"] = fields["point_expressed_in_body"] or "ground"
        forces.append(ExternalForceSpec(ef.get("name", ""), **fields))
    if not forces:
        raise InputError(name, "no <ExternalForce>", "at least one ExternalForce")
    datafile = (loads.findtext("datafile") or "").strip()
    if not datafile:
        raise InputError(name, "no <datafile>", "the name of the ground-reaction data file")
    return datafile, forces


def resolve_datafile(path, datafile: str) -> tuple[Path, str | None]:
    """Where the ground-reaction file an ExternalLoads file names is on this machine.

    Parameters
    ----------
    path : str or path-like
        The ExternalLoads XML.
    datafile : str
        Its ``<datafile>`` text, as written (relative to the XML's folder, or absolute, possibly a
        Windows path of the machine that wrote it).

    Returns
    -------
    Path
        The file: as written if it exists, else the file of the same name next to the XML.
    note : str or None
        One line saying that the name was used in place of a missing path; None when the path
        as written exists.

    Raises
    ------
    InputError
        Neither exists: names both places and that ``--grf`` (``grf=``) gives the file instead.

    Notes
    -----
    OpenSim's ExternalLoads often carry the absolute path of the machine they were written on
    (``C:\\Users\\...\\GRF_gait_15.mot``) while the file travels with the XML. The name is the last
    component of the path under both Windows (``\\``) and POSIX (``/``) separators.
    """
    xml = Path(os.fspath(path))
    written = Path(datafile) if Path(datafile).is_absolute() else xml.parent / datafile
    if written.is_file():
        return written, None
    name = PureWindowsPath(datafile).name
    beside = xml.parent / name
    if name and beside.is_file():
        return beside, (f"{xml.name}: datafile '{datafile}' does not exist here; using {name} next to the "
                        "ExternalLoads file")
    raise InputError(f"{xml}: <datafile>", datafile,
                     f"an existing ground-reaction file (looked for it as written and as {name or datafile!r} next to "
                     "the ExternalLoads file); give the file with --grf (grf= in Python)")
