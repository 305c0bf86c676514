"""tetherlib: a flexible space tether with a crawler mass (Fujii et al.), simulated.

The model is that of ``shared/MODEL.md``: N particles joined by massless rigid strings in a
400 km orbit, a frictionless crawler sliding along the tether and crossing its joints.
"""
from .params import MAST, MAST_6, TetherParams
from .result import SimulationError, SimulationResult
from .simulate import simulate
from .sweeps import sweep

__all__ = ["MAST", "MAST_6", "TetherParams", "SimulationError", "SimulationResult", "simulate", "sweep"]
__version__ = "0.1.0"
