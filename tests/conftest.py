"""Fixtures shared by the unit tests."""
import pytest


@pytest.fixture()
def counted(monkeypatch):
    """The calls of ``simulate`` made by ``tetherlib.analysis.elastic`` (its studies' runs), counted."""
    from tetherlib.analysis import elastic as el

    calls = []
    real = el.simulate

    def simulate(*args, **kwargs):
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(el, "simulate", simulate)
    return calls


def _sigint_at_its_default():
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture()
def foreground():
    """``preexec_fn`` for a child that must see Ctrl-C as a terminal's foreground job does.

    A shell starts its background jobs (``make test &``, ``nohup``) with SIGINT ignored, their
    children inherit that and Python then never raises KeyboardInterrupt: a test of the Ctrl-C
    path would see the run finish instead. The child gets SIGINT's default back before it starts.
    """
    return _sigint_at_its_default
