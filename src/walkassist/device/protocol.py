"""The device protocol: what every kind of passive device gives the gait NLP and the evaluation on a
fixed motion, so that a new kind is added in one place (one module with a :class:`Device` and its
:class:`Layout`).

Notes
-----
A device is split in two:

* its **layout** (:class:`Layout`, hashable): what a gait NLP is built for -- the kind, the bodies
  or the joint, the leg, whether it is clutched. Devices with equal layouts share one built NLP;
* its **numbers** (:attr:`Device.parameters`, SI units, in the order of
  :attr:`Layout.parameter_names`): stiffness, points, free length or rest angle, the clutch's
  window and lock. They are the NLP parameter ``"springs"`` (six per band, as before there were
  other kinds), so a stiffness sweep solves one NLP at other parameter values.

The layout's law :meth:`Layout.share` is written once on :mod:`walkassist.core.backend` and the
multibody recursion: from the coordinates ``q``, their rates ``qd`` and the phase of the gait cycle
(gait events enter through the clutch's window, :mod:`.clutch`) it gives the device's share of the
generalized forces, ``share = -Q``, so that

    tau_human = tau + sum_devices share,      Q = the device's generalized force on the body,

for NumPy columns over the frames of a motion (:func:`walkassist.device.assist`) and CasADi
symbols of a collocation node (:mod:`walkassist.gait.nlp`) alike. A device also gives its mirror
(the other leg's device, for the symmetric half-cycle NLP), its resolution on a motion
(:meth:`Device.on`: a clutch's window from the motion's events and its lock from the motion), its
record for files, an independent evaluation as external loads (for tests and OpenSim checks), and
its OpenSim force where OpenSim has an equivalent.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np


def mirrored_name(name: str) -> str:
    """The other leg's body or coordinate (``thigh_r`` <-> ``thigh_l``); pelvis, trunk, head and the
    lumbar and neck joints are their own."""
    if name.endswith("_r"):
        return name[:-2] + "_l"
    if name.endswith("_l"):
        return name[:-2] + "_r"
    return name


class Layout(ABC):
    """What a gait NLP is built for, of one device (module Notes). Subclasses are hashable.

    Attributes
    ----------
    parameter_names : tuple of str
        The device's numbers, in order (SI units: m, N/m, N m/rad, rad, fractions of the cycle).
    lock_index : int or None
        Index in the numbers of the quantity the clutch locks at engagement (free length, rest
        angle); None for an unclutched device.
    """

    parameter_names: tuple[str, ...]

    @property
    def lock_index(self) -> int | None:
        return None

    @property
    def phased(self) -> bool:
        """Whether the law needs the phase of the gait cycle (a clutched device)."""
        return self.lock_index is not None

    @property
    def side(self) -> str:
        """The leg whose events time a clutch (``"r"`` or ``"l"``); ``"r"`` for unclutched devices."""
        return "r"

    @abstractmethod
    def share(self, model, numbers, q, qd=None, phase=None, smooth: bool = True) -> list:
        """The device's share ``-Q`` of the generalized forces, one column per coordinate (N, N m).

        Parameters
        ----------
        model : HumanModel
        numbers : sequence
            The device's numbers (:attr:`parameter_names`), NumPy values or CasADi expressions.
        q, qd : sequence of columns
            Coordinates (m, rad) and rates, NumPy arrays over frames or CasADi expressions.
        phase : column, optional
            The right leg's phase of the gait cycle (fraction; needed by clutched devices).
        smooth : bool
            The smooth (C-infinity) law of the NLP instead of the exact one.
        """

    def locked_quantity(self, model, numbers, q):
        """The quantity the clutch locks (length m, angle rad) at ``q`` (columns) with the device's
        ``numbers``; clutched layouts only."""
        raise NotImplementedError(f"{type(self).__name__} has no clutch")

    @abstractmethod
    def mirror(self) -> "Layout":
        """The layout of the other leg's device."""


@dataclass
class DeviceState:
    """A device over a gait cycle (arrays over the gait's frames).

    Attributes
    ----------
    device : Device
        The device as worn (resolved on the gait, :meth:`Device.on`).
    quantity : ndarray (frames,)
        Its length (m) or joint angle (rad).
    rate : ndarray (frames,)
        Its rate, m/s or rad/s.
    load : ndarray (frames,)
        Tension (N, >= 0) or the torque it applies to the joint coordinate (N m).
    engagement : ndarray (frames,)
        Clutch engagement in [0, 1] (ones for an unclutched device).
    power : ndarray (frames,)
        Power the device delivers to the body, ``Q . qd``, W.
    generalized_forces : ndarray (frames, n_q)
        ``Q``, N or N m per coordinate.
    """

    device: object
    quantity: np.ndarray
    rate: np.ndarray
    load: np.ndarray
    engagement: np.ndarray
    power: np.ndarray
    generalized_forces: np.ndarray


#: Every kind of device by its ``kind`` (filled as the kinds' classes are defined): what a record is read with.
DEVICE_KINDS: dict[str, type] = {}


class Device(ABC):
    """A passive device worn during a gait (module Notes). Subclasses are frozen dataclasses with a
    ``name`` and their numbers.

    Attributes
    ----------
    kind : str
        The kind's name in files and configurations.
    name : str
        The device's name (unique among the devices worn together).
    stiffness : float
        N/m (bands) or N m/rad (rotary springs).
    """

    kind: ClassVar[str]

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        DEVICE_KINDS[cls.kind] = cls

    @classmethod
    @abstractmethod
    def from_record(cls, record: dict, field: str = "device") -> "Device":
        """The device of its :meth:`record` (``clutch`` rules read by :func:`.clutch.rule_from_record`)."""

    @property
    @abstractmethod
    def layout(self) -> Layout:
        """What a gait NLP is built for (module Notes)."""

    @property
    @abstractmethod
    def parameters(self) -> np.ndarray:
        """The numbers of :attr:`layout`'s ``parameter_names`` (SI units)."""

    @abstractmethod
    def with_stiffness(self, stiffness: float) -> "Device":
        """The same device with another stiffness (a sweep's condition)."""

    @abstractmethod
    def mirror(self) -> "Device":
        """The other leg's device (bodies or joint of the other leg, same numbers)."""

    def on(self, gait) -> "Device":
        """The device as worn on ``gait``: a clutch's window from the gait's events and its lock
        from the gait's motion (:mod:`.clutch`); the device itself when it has nothing to resolve."""
        return self

    def with_numbers(self, numbers) -> "Device":
        """The device with its numbers replaced by ``numbers`` (a solution's, in the order of the
        layout's ``parameter_names``)."""
        raise NotImplementedError

    @abstractmethod
    def state(self, gait, smooth: bool = False) -> DeviceState:
        """The device over ``gait`` (:class:`DeviceState`), with the exact or the smooth law."""

    @abstractmethod
    def external_loads(self, gait) -> list:
        """The device as external loads (``walkassist.model.PointForce``, with pure moments for
        rotary springs) on the gait's bodies: an evaluation independent of :meth:`Layout.share`,
        through ``HumanModel.inverse_dynamics(..., external_forces=...)``."""

    @abstractmethod
    def record(self) -> dict:
        """JSON-ready record (``kind``, ``name`` and the numbers with units in the keys)."""

    @abstractmethod
    def opensim_force(self, model, field: str = "device") -> ET.Element:
        """The device's OpenSim force (:func:`walkassist.model.opensim.write_osim`), or an XML
        comment saying why OpenSim has no equivalent."""


def frame_phase(gait) -> np.ndarray:
    """The right leg's phase of each frame of ``gait``, fraction of the cycle (0 at t = 0)."""
    time = np.asarray(gait.time, dtype=float)
    return (time - time[0]) / (time[-1] - time[0])


def state_from_share(device, gait, share: list, quantity, rate, load, engagement) -> DeviceState:
    """A :class:`DeviceState` from the device's share columns (``Q = -share``) and its own quantities."""
    frames = len(gait.time)
    forces = -np.column_stack([np.broadcast_to(np.asarray(s, dtype=float), (frames,)) for s in share])
    as_frames = [np.broadcast_to(np.asarray(x, dtype=float), (frames,)).copy()
                 for x in (quantity, rate, load, engagement)]
    return DeviceState(device, *as_frames, np.einsum("fi,fi->f", forces, gait.qd), forces)
