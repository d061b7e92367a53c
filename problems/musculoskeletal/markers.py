"""Markers: points fixed in a segment (an OpenSim MarkerSet), placed by forward kinematics."""
from dataclasses import dataclass

import numpy as np

from problems.errors import ModelError


@dataclass
class Marker:
    """A point fixed in ``segment`` at ``location`` (segment frame, m)."""
    name: str
    segment: str
    location: np.ndarray

    def __post_init__(self):
        self.location = np.asarray(self.location, dtype=float).reshape(-1)
        if self.location.size not in (2, 3) or not np.all(np.isfinite(self.location)):
            raise ModelError(f"marker {self.name!r}: location must be 2 or 3 finite numbers, got "
                             f"{self.location.tolist()}")
