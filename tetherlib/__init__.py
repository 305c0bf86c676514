"""tetherlib: a flexible space tether with a crawler mass (Fujii et al.), simulated.

N particles joined by massless rigid strings in a 400 km orbit, a frictionless crawler sliding
along the tether and crossing its joints; the model is described in ``docs/model.md``. Layers,
each importing only those below it: ``core`` (compiled kernels), ``model`` (parameters, system,
``simulate``), ``reference`` (dense oracle, scipy driver), ``analysis``, ``views``, ``apps``.
"""
from .analysis.sweeps import sweep
from .model.params import MAST, MAST_6, TetherParams
from .model.result import SimulationError, SimulationInterrupted, SimulationResult
from .model.simulate import simulate
from .model.system import build_system

__all__ = ["MAST", "MAST_6", "TetherParams", "SimulationError", "SimulationInterrupted",
           "SimulationResult", "build_system", "simulate", "sweep"]
__version__ = "0.2.0"
