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
