"""Stopping a training run cleanly: Ctrl-C and SIGTERM, and training that diverges.

A signal that raised ``KeyboardInterrupt`` wherever it landed could cut SB3 between counting
a step and storing its transition, or cut a checkpoint save. :class:`StopRequests` turns
SIGINT and SIGTERM (what ``timeout``, schedulers and ``docker stop`` send) into a request that
the checkpoint callback honours at the next rollout boundary (off-policy: the next step; on-policy:
the end of the rollout and its update), where model, buffer, random generators and environments
agree, so that the resumed run continues exactly as if never stopped; further
signals while it saves are only counted, so the save always completes. A third signal outside
a save gives up at once (``KeyboardInterrupt``), for a run stuck in its environment.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

import torch as th

#: Signals that request a stop.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequested(Exception):  # noqa: N818  (a request, not an error)
    """Raised by the checkpoint callback once the checkpoint of a requested stop is saved."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class TrainingDiverged(Exception):  # noqa: N818
    """The loss or a parameter is no longer finite."""


class StopRequests:
    """Context manager installing the handlers (main thread only; restored on exit)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.count = 0
        self.saving = False
        self._previous: dict[int, Any] = {}

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def __enter__(self) -> StopRequests:
        if threading.current_thread() is threading.main_thread():
            for sig in STOP_SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    @contextmanager
    def saving_section(self) -> Iterator[None]:
        """Signals arriving inside only count (the save is never cut)."""
        self.saving = True
        try:
            yield
        finally:
            self.saving = False

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.count += 1
        if self.signum is None:
            self.signum = signum
            name = signal.Signals(signum).name
            print(f"tubeclimb: {name}: saving a checkpoint, then stopping", file=sys.stderr)
        elif self.count >= 3 and not self.saving:
            raise KeyboardInterrupt


def non_finite_reason(loss: float | None, parameters: list[th.Tensor]) -> str:
    """Why training must stop ('' when the loss and every parameter are finite)."""
    if loss is not None and not math.isfinite(loss):
        return f"loss is {loss}"
    for index, tensor in enumerate(parameters):
        if not bool(th.isfinite(tensor).all()):
            return f"parameter tensor {index} {tuple(tensor.shape)} is not finite"
    return ""
