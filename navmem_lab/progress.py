"""navmem_lab.progress: what a long run tells while it runs, on stderr, with counts and an ETA.

A lab function that takes ``progress`` accepts either a plain callable, called with one message
(a line) at each milestone, or a Progress, which also draws bars: a phase of known length asks
for one with progress_bar(progress, total, what), steps it as its parts end, and closes it.
Given a plain callable, the bar tells it each step's message with the count before it (and, for
steps without a message, the count at every tenth of the way); given None, it does nothing.
The `navmem` commands pass a Progress: its bars (tqdm: count, rate, elapsed time and ETA) go to
stderr, and are not drawn when stderr is not a terminal (a log or a pipe gets the lines only, so
that it stays readable) or with ``quiet=True`` (--quiet), which silences the lines too.

Uses from navmem.py: nothing (navmem.py's own functions report through plain callbacks).
"""

from __future__ import annotations

import sys
import time


class Progress:
    """Messages and tqdm bars on stderr for the command line.

    >>> say = Progress()                                    # each line comes with the seconds so far
    >>> say("image module, map paper: class of region 86.8% on held-out entry views (1-NN 86.6%)")
    >>> with progress_bar(say, 15, "behaviours") as bar:    # behaviours: 7/15 [00:31<00:36, ...]
    ...     bar.step("cross_corridor: 1506 activations learning, table kept after 10001 (100%), "
    ...              "39/40 right in testing")
    """

    def __init__(self, quiet: bool = False, file=None):
        self.quiet = quiet
        self.file = file if file is not None else sys.stderr
        self.start = time.perf_counter()

    @property
    def bars(self) -> bool:
        """Whether bars are drawn: not quiet, and the file is a terminal."""
        isatty = getattr(self.file, "isatty", None)
        return not self.quiet and bool(isatty and isatty())

    def __call__(self, message: str) -> None:
        if self.quiet:
            return
        line = f"  [{time.perf_counter() - self.start:5.1f} s] {message}"
        if self.bars:
            from tqdm import tqdm
            tqdm.write(line, file=self.file)            # above the bar, which is drawn again below
        else:
            print(line, file=self.file, flush=True)

    def bar(self, total: int, what: str, unit: str = "it"):
        """A bar of ``total`` steps named ``what``: see progress_bar."""
        return progress_bar(self, total, what, unit)

    def __repr__(self):
        return f"Progress({'quiet' if self.quiet else 'bars' if self.bars else 'messages only'})"


class _Bar:
    """A phase of known length: step() as each part ends; a context manager that closes the bar."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        pass

    def count(self, done: int, total: int | None = None) -> None:
        """Move on to ``done`` steps (of ``total``, if the phase learns its length only now): a callback
        for navmem.py's ``count(done, total)`` parameters."""
        if total is not None:
            self._total(total)
        self.step(None, done - self.n)
        if total is not None and done >= total:
            self.close()                    # the phase goes on (fitting), the count is done


class _TqdmBar(_Bar):
    """A tqdm bar on the Progress's file: count, rate, elapsed and ETA; the last step's message beside them."""

    def __init__(self, file, total: int, what: str, unit: str):
        from tqdm import tqdm
        self.tqdm = tqdm(total=total, desc=what, unit=unit, file=file, leave=True, dynamic_ncols=True,
                         mininterval=0.5, smoothing=0.1)

    @property
    def n(self) -> int:
        return self.tqdm.n

    def _total(self, total: int) -> None:
        self.tqdm.total = total

    def step(self, message: str | None = None, n: int = 1) -> None:
        if message:
            self.tqdm.set_postfix_str(message if len(message) <= 40 else message[:37] + "...", refresh=False)
        self.tqdm.update(n)

    def close(self) -> None:
        self.tqdm.close()


class _CountingBar(_Bar):
    """The bar of a plain callable (or of a Progress without a terminal): each step's message as a line,
    with the count before it; steps without a message are told at every tenth of the way."""

    def __init__(self, say, total: int, what: str):
        self.say, self.total, self.what, self.n, self.told = say, total, what, 0, 0

    def _total(self, total: int) -> None:
        self.total = total

    def step(self, message: str | None = None, n: int = 1) -> None:
        self.n += n
        if self.say is None:
            return
        tenth = 10 * self.n // max(1, self.total)
        if message:
            self.told = tenth
            self.say(f"{self.what} {self.n}/{self.total}: {message}")
        elif tenth > self.told:
            self.told = tenth
            self.say(f"{self.what}: {self.n}/{self.total}")


def progress_bar(progress, total: int, what: str, unit: str = "it") -> _Bar:
    """A bar of ``total`` steps for the phase ``what``; call ``step(message=None, n=1)`` as parts end,
    and close it (or use it in a ``with``). For a Progress on a terminal a tqdm bar with counts and
    an ETA, for a plain callable (or a Progress writing to a log) a line per step's message with its
    count, for None nothing."""
    if isinstance(progress, Progress):
        if progress.quiet:
            return _CountingBar(None, total, what)
        if progress.bars:
            return _TqdmBar(progress.file, total, what, unit)
    return _CountingBar(progress if callable(progress) else None, total, what)
