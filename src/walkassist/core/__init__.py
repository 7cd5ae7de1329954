"""The shared core below every layer: atomic files, the NumPy/CasADi backend, numerical guards,
labels, validators, worker processes, progress and configuration files.

Nothing here knows about bodies, devices or gaits; every layer may import from it (see
docs/architecture.md).
"""
