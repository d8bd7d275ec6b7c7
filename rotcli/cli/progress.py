"""A row counter on stderr for long runs (only when stderr is a terminal, unless forced)."""

from __future__ import annotations

import sys
import time


DELAY = 1.0  # seconds of work before anything shows


class Progress:
    """Shows 'label: N rows (R rows/s)' on stderr once the work has run for over a second."""

    def __init__(self, enabled: bool | None = None, label: str = "working", delay: float | None = None, stream=None):
        self.stream = stream or sys.stderr
        if enabled is None:
            try:
                enabled = self.stream.isatty()
            except (AttributeError, ValueError):
                enabled = False
        self.enabled = bool(enabled)
        self.label = label
        self.delay = DELAY if delay is None else delay
        self.start = time.monotonic()
        self.last = 0.0
        self.rows = 0
        self.shown = False

    def update(self, rows: int) -> None:
        self.rows += rows
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self.start < self.delay or now - self.last < 0.2:
            return
        self.last = now
        rate = self.rows / max(now - self.start, 1e-9)
        self.stream.write(f"\rrotcli {self.label}: {self.rows:,} rows ({rate:,.0f} rows/s)")
        self.stream.flush()
        self.shown = True

    def stage(self, text: str) -> None:
        """Show a step of the work that has no row counter (resample's interpolation), once
        the work has run for over a second."""
        if not self.enabled or time.monotonic() - self.start < self.delay:
            return
        self.stream.write(f"\r\x1b[Krotcli {text}")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self.shown = False
