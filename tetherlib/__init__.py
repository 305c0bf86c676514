"""tetherlib: a flexible space tether with a crawler mass (Fujii et al.), simulated.

N particles joined by massless rigid strings in a 400 km orbit, a frictionless crawler sliding
along the tether and crossing its joints; the model is described in ``docs/model.md``. Layers,
each importing only those below it: ``core`` (compiled kernels), ``model`` (parameters, system,
``simulate``), ``reference`` (dense oracle, scipy driver), ``analysis``, ``views``, ``apps``.
At the top level: ``simulate``, ``sweep``, ``load`` (a result saved by ``SimulationResult.save`` or
``python -m tetherlib simulate --out``), ``TetherParams`` with Table 1 as ``MAST`` and ``MAST_6``.
"""
import sys as _sys

try:
    from .analysis.sweeps import sweep
    from .model.params import MAST, MAST_6, TetherParams
    from .model.result import SimulationError, SimulationInterrupted, SimulationResult
    from .model.simulate import simulate
    from .model.system import build_system
except KeyboardInterrupt:
    if _sys.argv[:1] != ["-m"]:  # imported from Python: Ctrl-C stays a KeyboardInterrupt
        raise
    # loaded by ``python -m tetherlib`` (argv[0] is "-m" until the module runs): one line, 130
    _sys.stderr.write("tetherlib: interrupted\n")
    raise SystemExit(130) from None



def load(path, max_bytes: float | None = None) -> "SimulationResult":
    """Read a result written by ``SimulationResult.save`` or ``simulate --out`` (``.npz`` or ``.nc``).

    The same as :meth:`SimulationResult.load`: the file's layout, shapes and metadata are checked
    before its arrays are loaded; ``max_bytes`` (bytes, default 2 GiB) refuses larger files.
    """
    return SimulationResult.load(path, max_bytes=max_bytes)


__all__ = ["MAST", "MAST_6", "TetherParams", "SimulationError", "SimulationInterrupted",
           "SimulationResult", "build_system", "load", "simulate", "sweep"]
__version__ = "0.2.0"
