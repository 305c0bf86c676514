"""``python -m tetherlib``: the command line of ``tetherlib.apps.cli``.

Ctrl-C ends it with one line and status 130, never a traceback: here while the command line
loads, in ``cli.main`` while a command runs (the package itself is loaded before this module
runs, so Ctrl-C during that import is handled in ``tetherlib/__init__.py``).
"""
import sys

try:
    from .apps.cli import main
except KeyboardInterrupt:
    sys.stderr.write("tetherlib: interrupted\n")
    sys.exit(130)

sys.exit(main())
