"""A dependency-free progress bar on stderr, shown only for work that lasts more than a second."""
from __future__ import annotations

import sys
import time
from typing import IO, Iterable, Iterator, TypeVar

T = TypeVar("T")


class Progress:
    """``with Progress(total, "label") as bar: ... bar.update()``.

    Nothing is printed until ``delay`` seconds have passed, so quick jobs stay silent; on a
    terminal the bar redraws in place, otherwise a line is written at every quarter. A
    disabled bar (``enabled=False``) only counts.
    """

    def __init__(self, total: int, label: str = "", stream: IO[str] | None = None,
                 enabled: bool = True, delay: float = 1.0, width: int = 30):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.delay = delay
        self.width = width
        self.count = 0
        self._t0 = time.monotonic()
        self._shown = False
        self._last_quarter = -1
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._drawn = -1

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def update(self, n: int = 1, label: str | None = None) -> None:
        self.count = min(self.count + n, self.total)
        if label is not None:
            self.label = label
        self._draw()

    def _draw(self, final: bool = False) -> None:
        if not self.enabled:
            return
        elapsed = time.monotonic() - self._t0
        if elapsed < self.delay and not (final and self._shown):
            return
        frac = self.count / self.total
        if self._tty:
            done = int(round(self.width * frac))
            bar = "#" * done + "." * (self.width - done)
            self.stream.write(f"\r[{bar}] {self.count}/{self.total} {elapsed:6.1f}s {self.label[:40]:<40}")
            if final:
                self.stream.write("\n")
        else:
            quarter = int(4 * frac)
            if (quarter == self._last_quarter and not final) or (final and self._drawn == self.count):
                return
            self._last_quarter = quarter
            self.stream.write(f"  {self.count}/{self.total} ({100 * frac:3.0f}%) {elapsed:6.1f}s {self.label}\n")
        self.stream.flush()
        self._shown = True
        self._drawn = self.count

    def close(self) -> None:
        if self._shown:
            self._draw(final=True)

    def iterate(self, items: Iterable[T], label: str | None = None) -> Iterator[T]:
        for item in items:
            yield item
            self.update(1, label)


def silent(total: int = 1) -> Progress:
    return Progress(total, enabled=False)
