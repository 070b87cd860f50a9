"""Progress bars for long commands (evaluate, compare, validate): tqdm on a terminal's stderr, nothing
when stderr is not a terminal (a pipe, a file, CI) or when asked to be quiet, so logs stay clean."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any


def wanted(quiet: bool = False) -> bool:
    """Whether to draw a bar: not quiet, and stderr is a terminal."""
    return not quiet and sys.stderr.isatty()


def bar(total: float, *, description: str, unit: str, quiet: bool = False) -> Any:
    """A tqdm bar (closed by the caller), or None when no bar is wanted."""
    if not wanted(quiet):
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=description, unit=unit, leave=False, dynamic_ncols=True, file=sys.stderr)


@contextmanager
def counted_lines(total: int, *, description: str, unit: str, quiet: bool = False,
                  plain: Callable[[str], None] = print) -> Iterator[Callable[[str], None]]:
    """A log callable for a command that logs one line per unit of work: on a terminal the lines print
    above a bar that counts them; otherwise they go to ``plain``."""
    counter = bar(total, description=description, unit=unit, quiet=quiet)
    if counter is None:
        yield plain
        return

    def log(line: str) -> None:
        counter.write(line)
        counter.update(1)

    try:
        yield log
    finally:
        counter.close()


class PathProgress:
    """An ``evaluate(progress=...)`` callable: a bar of the path's metres done, the simulated time beside."""

    def __init__(self, description: str, quiet: bool = False) -> None:
        self.description, self.quiet = description, quiet
        self._bar: Any = None
        self._done_m = 0.0

    def __call__(self, time_s: float, path_s_m: float, path_length_m: float) -> None:
        if self._bar is None:
            self._bar = bar(round(path_length_m, 1), description=self.description, unit="m", quiet=self.quiet)
            if self._bar is None:
                return
        done = round(min(path_s_m, path_length_m), 1)
        self._bar.set_postfix_str(f"t = {time_s:.0f} s", refresh=False)
        self._bar.update(done - self._done_m)
        self._done_m = done

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


class TimeProgress:
    """A ``simulate(progress=...)`` callable: a bar of simulated seconds done, with tqdm's elapsed and
    remaining wall time (the estimate a long scenario needs)."""

    def __init__(self, description: str, quiet: bool = False) -> None:
        self.description, self.quiet = description, quiet
        self._bar: Any = None
        self._done_s = 0.0

    def __call__(self, time_s: float, duration_s: float) -> None:
        if self._bar is None:
            self._bar = bar(round(duration_s, 1), description=self.description, unit="sim-s", quiet=self.quiet)
            if self._bar is None:
                return
        done = round(min(time_s, duration_s), 1)
        self._bar.update(done - self._done_s)
        self._done_s = done

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
