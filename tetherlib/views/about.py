"""What a notebook's About cell prints: the versions behind its stored outputs."""
from __future__ import annotations

import platform
from importlib.metadata import PackageNotFoundError, version

from .. import __version__

#: the packages whose versions the About cell reports, in that order
PACKAGES = ("numpy", "scipy", "numba", "matplotlib", "ipywidgets")


def versions() -> dict[str, str]:
    """Versions of python, tetherlib and :data:`PACKAGES` ("not installed" where missing)."""
    found = {"python": platform.python_version(), "tetherlib": __version__}
    for name in PACKAGES:
        try:
            found[name] = version(name)
        except PackageNotFoundError:
            found[name] = "not installed"
    return found


def about() -> None:
    """Print :func:`versions` on one line, e.g. ``python 3.11.7 | tetherlib 0.2.0 | numpy 2.4.6 | ...``."""
    print(" | ".join(f"{name} {v}" for name, v in versions().items()))
