"""Progress of work made of many cases (a sweep, a set of independent runs): cases done, time left.

Where a person watches (a terminal on stderr, or a Jupyter kernel), a tqdm bar: ``sweep:
40%|####   | 8/20 [00:32<00:48, 4.0s/case]`` (done/total [elapsed<left]). Where nobody watches
live (stderr is a file or a pipe: a batch job's log), a carriage-return animation would only
garble the log, so plain lines are written instead, at most one every ``every`` seconds and one
at the end: ``sweep: 8/20 cases done, 32 s elapsed, about 48 s left``. tqdm is imported only
when a bar is drawn.
"""
from __future__ import annotations

import sys
import time

#: seconds between two plain progress lines (no terminal)
EVERY = 30.0


def _duration(seconds: float) -> str:
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def watched(stream=None) -> bool:
    """Whether a person sees ``stream`` (default stderr) live: a terminal, or a Jupyter kernel
    (where tqdm draws a widget)."""
    stream = sys.stderr if stream is None else stream
    if "ipykernel" in sys.modules:
        return True
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


class Progress:
    """Cases done out of ``total`` and the time left, on stderr; ``update()`` after each case.

    Parameters
    ----------
    total : int
        Cases in all.
    initial : int
        Cases already done before this run (a resumed sweep): counted as done, not in the rate.
    desc : str
        The line's prefix (what runs).
    unit : str
        What is counted, singular (``case``, ``run``).
    every : float
        Seconds between two plain lines when stderr is not watched (see :func:`watched`).
    """

    def __init__(self, total: int, initial: int = 0, desc: str = "sweep", unit: str = "case", every: float = EVERY):
        self.total, self.initial, self.n = int(total), int(initial), int(initial)
        self.desc, self.unit, self.every = desc, unit, every
        self.t0 = self._last = time.monotonic()
        self.bar = None
        if watched():
            from tqdm.auto import tqdm
            self.bar = tqdm(total=self.total, initial=self.initial, unit=unit, desc=desc, file=sys.stderr)

    def line(self) -> str:
        """The plain progress line: done/total, elapsed, and (once a case has run) the time left."""
        elapsed = time.monotonic() - self.t0
        ran = self.n - self.initial
        text = f"{self.desc}: {self.n}/{self.total} {self.unit}s done, {_duration(elapsed)} elapsed"
        if 0 < ran and self.n < self.total:
            text += f", about {_duration(elapsed / ran * (self.total - self.n))} left"
        return text

    def update(self, n: int = 1) -> None:
        self.n += n
        if self.bar is not None:
            self.bar.update(n)
            return
        now = time.monotonic()
        if now - self._last >= self.every and self.n < self.total:
            self._last = now
            print(self.line(), file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.n > self.initial:  # the last line: how long the work took
            print(self.line(), file=sys.stderr, flush=True)

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False
