"""Gait data: the :class:`~.result.Gait` result (:mod:`.result`) and its folder (:mod:`.storage`),
gaits from a lab's files and the normative adult (:mod:`.lab`), the reference data of Bovi et al.
2011 (:mod:`.reference`), the validation against them (:mod:`.validation`), and a synthetic motion
for tests and benchmarks (:mod:`.synthetic`)."""

from .lab import from_data, hip_in_pelvis_of_osim, normative

__all__ = ["from_data", "hip_in_pelvis_of_osim", "normative"]
