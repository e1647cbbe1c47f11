"""Ctrl-C during a run: finish the step, write a checkpoint, then stop.

A ``KeyboardInterrupt`` raised in the middle of a step would leave the simulation half updated,
and a checkpoint written from it could not resume to the uninterrupted result. Inside
:func:`deferred_interrupt` the first SIGINT only sets a flag; the run loop looks at it between
steps (``requested()``), writes its checkpoint and raises ``KeyboardInterrupt`` itself. A
second SIGINT interrupts at once (the default behaviour), for a step that hangs. Outside the
main thread, where Python cannot install signal handlers, nothing is deferred.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from typing import Callable, Iterator


@contextmanager
def deferred_interrupt() -> Iterator[Callable[[], bool]]:
    """Context manager yielding ``requested() -> bool``: whether Ctrl-C was pressed."""
    flag = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield flag.is_set
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is None:  # installed from C: restore Python's own
        previous = signal.default_int_handler

    def handler(signum, frame):
        if flag.is_set():  # the second Ctrl-C: do not wait for the step
            signal.signal(signal.SIGINT, previous)
            raise KeyboardInterrupt
        flag.set()

    signal.signal(signal.SIGINT, handler)
    try:
        yield flag.is_set
    finally:
        signal.signal(signal.SIGINT, previous)
