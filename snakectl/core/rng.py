"""Random streams drawn from a scenario's ``seed``: one independent stream per purpose.

Each purpose (sensor noise, wheel friction, terrain, ...) has its own stream, so that adding a
random element to a scenario leaves every other element's draws unchanged, and the same seed
always gives the same numbers (PCG64 seeded through a SeedSequence of the seed and the
purpose's name).
"""

from __future__ import annotations

import hashlib

import numpy as np


def stream(seed: int, purpose: str) -> np.random.Generator:
    """The generator of one purpose for a scenario seed.

    Parameters
    ----------
    seed : int
        The scenario's ``seed`` (>= 0).
    purpose : str
        A fixed name, e.g. ``"sensor_noise"``.

    Returns
    -------
    numpy.random.Generator
    """
    key = int.from_bytes(hashlib.sha256(purpose.encode()).digest()[:8], "little")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), key])))


__all__ = ["stream"]
