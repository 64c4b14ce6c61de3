"""Replicas gone silent: one with queries out and no reply of any kind for longer than
``SILENT_AFTER`` is passed over by new predicts until it answers again (a cut link or a frozen
host keeps its liveliness token until the lease expires; meanwhile every query sent to it would
wait out its whole timeout). As ``neurosym_client::silence`` in the Rust client."""

from __future__ import annotations

import threading
import time

#: Seconds a replica with queries out may go without any reply before it is passed over.
SILENT_AFTER = 0.2


class Silences:
    """The replicas' silences, shared by every predict of a client (thread-safe)."""

    def __init__(self):
        self._lock = threading.Lock()
        # zid -> [queries out, since when out without a reply (None: none out)]
        self._watches: dict[str, list] = {}

    def sent(self, zid: str) -> None:
        """A query is sent to ``zid`` now."""
        with self._lock:
            w = self._watches.setdefault(zid, [0, None])
            w[0] += 1
            if w[1] is None:
                w[1] = time.monotonic()

    def ended(self, zid: str, replied: bool) -> None:
        """A query to ``zid`` ended, with a reply from it (``replied``) or without (a timeout)."""
        with self._lock:
            w = self._watches.get(zid)
            if w is None:
                return
            w[0] = max(0, w[0] - 1)
            if w[0] == 0:
                w[1] = None
            elif replied:
                w[1] = time.monotonic()

    def silent(self) -> list[str]:
        """The replicas silent now."""
        now = time.monotonic()
        with self._lock:
            return [z for z, (_, since) in self._watches.items()
                    if since is not None and now - since > SILENT_AFTER]

    def retain(self, known: list[str]) -> None:
        """Forgets replicas no longer known."""
        with self._lock:
            for zid in [z for z in self._watches if z not in known]:
                del self._watches[zid]
