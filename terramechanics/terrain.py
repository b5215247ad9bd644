"""Terrain: surface elevation and soil per location (paper Sec. 2.5).

A terrain answers two questions for a world point (x, y): the surface height z and its gradient,
and the soil found there. Penetration is measured vertically and the normal force acts along the
element normal, as in the authors' model (facts sheet §7).
"""
from __future__ import annotations

from dataclasses import dataclass

from bunker_exudyn.terramechanics.soils import Soil


@dataclass(frozen=True)
class FlatTerrain:
    """Horizontal plane z = height_m with one soil everywhere.

    Attributes
    ----------
    soil : Soil
        Soil (or rigid surface) of the whole plane.
    height_m : float
        Surface height. [m]
    """

    soil: Soil
    height_m: float = 0.0
    name: str = "flat"

    def height(self, x_m: float, y_m: float) -> float:
        """Surface height at (x, y). [m]"""
        return self.height_m

    def gradient(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Surface slope (dz/dx, dz/dy). [-]"""
        return (0.0, 0.0)

    def soil_at(self, x_m: float, y_m: float) -> Soil:
        """Soil at (x, y)."""
        return self.soil

    @property
    def is_uniform(self) -> bool:
        return True
