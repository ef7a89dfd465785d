"""Stopping a training run cleanly: Ctrl-C or SIGTERM finish the iteration and checkpoint."""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from spotter.train.trainer import Trainer


@contextlib.contextmanager
def stop_on_signals(trainer: "Trainer"):
    """Ctrl-C or SIGTERM: the trainer finishes its iteration and checkpoints; a second Ctrl-C aborts at once."""

    def stop(signum, frame):
        trainer.request_stop()
        print("stopping after this iteration (Ctrl-C again to abort at once)", flush=True)
        signal.signal(signal.SIGINT, signal.default_int_handler)

    if threading.current_thread() is not threading.main_thread():  # handlers can only be set from the main thread
        yield
        return
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
