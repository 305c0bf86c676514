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


@pytest.fixture(scope="session", autouse=True)
def sigint_as_in_a_terminal():
    """Ctrl-C as a terminal's foreground job sees it, in this process and every child it starts.

    A shell starts its background jobs (``make test &``, ``nohup``) with SIGINT ignored, and an
    ignored signal stays ignored through fork and exec: the tests that send SIGINT to a child (the
    CLI's and the app's Ctrl-C paths) would see it run on. A handled signal is reset to its default
    by exec, so installing Python's handler here gives every child the default back.
    """
    import signal

    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
