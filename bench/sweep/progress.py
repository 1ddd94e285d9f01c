"""A progress line for long sweeps: runs done / total, the last run, elapsed time, ETA."""

from __future__ import annotations

import sys
import time


class Progress:
    """Reports finished runs on ``stream``.

    On a terminal one line is redrawn after every run (carriage return); elsewhere (a log, CI)
    a plain line is printed every tenth of the sweep or every ``interval_s``, whichever comes
    first, and at the end.

    Parameters
    ----------
    total : runs to do in this invocation
    stream : text stream, default stderr
    enabled : False prints nothing (``--quiet``)
    interval_s : s between plain lines at most
    clock : a monotonic clock, s
    """

    def __init__(self, total: int, stream=None, enabled: bool = True, interval_s: float = 60.0,
                 clock=time.monotonic):
        self.total = total
        self.done = 0
        self._stream = stream if stream is not None else sys.stderr
        self._enabled = enabled and total > 0
        self._terminal = bool(getattr(self._stream, "isatty", lambda: False)())
        self._interval_s = interval_s
        self._clock = clock
        self._started = clock()
        self._last_line = self._started
        self._width = 0

    def update(self, row: dict) -> None:
        """Count one finished run (a results row)."""
        self.done += 1
        if not self._enabled:
            return
        now = self._clock()
        line = self._line(row, now)
        if self._terminal:
            self._stream.write("\r" + line.ljust(self._width))
            self._width = len(line)
            if self.done == self.total:
                self._stream.write("\n")
        elif (self.done == self.total or now - self._last_line >= self._interval_s
              or self.done * 10 // self.total > (self.done - 1) * 10 // self.total):
            self._stream.write(line + "\n")
            self._last_line = now
        self._stream.flush()

    def close(self) -> None:
        """End the redrawn line (after an interruption)."""
        if self._enabled and self._terminal and 0 < self.done < self.total:
            self._stream.write("\n")
            self._stream.flush()

    def _line(self, row: dict, now: float) -> str:
        elapsed = now - self._started
        eta = elapsed / self.done * (self.total - self.done)
        return (f"[{self.done}/{self.total} {100 * self.done // self.total}%] {row['method']} on "
                f"{row['task']} seed {row['seed']}: {row['status']} | elapsed {_clock_text(elapsed)}, "
                f"ETA {_clock_text(eta)}")


def _clock_text(seconds: float) -> str:
    """``h:mm:ss``."""
    whole = int(round(seconds))
    return f"{whole // 3600}:{whole // 60 % 60:02d}:{whole % 60:02d}"
