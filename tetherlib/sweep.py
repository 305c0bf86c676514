"""CLI glue of ``python -m tetherlib sweep``; the implementation is in ``tetherlib.sweeps``."""
from .sweeps import add_arguments, run

__all__ = ["add_arguments", "run"]
