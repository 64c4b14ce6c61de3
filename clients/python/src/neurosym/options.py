"""``ClientOptions`` and ``OverloadBackoff``: the timeout, the retry budget and the backoff.

The defaults are the Rust client's (``neurosym_client::ClientOptions``): 2 s per attempt, one
retry, 5 ms doubling to 200 ms with jitter after ``overloaded``, at most 16 times. The policy
that uses them is ``neurosym.retry`` (docs/client.md, "Discovery, spreading and retries").
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Iterator


@dataclass(frozen=True)
class OverloadBackoff:
    """The waits after ``overloaded`` replies: delay ``n`` (from 0) is
    ``min(min_delay · 2ⁿ, max_delay)`` plus a uniform jitter of up to as much again."""

    min_delay: float = 0.005
    """The first delay, seconds (before jitter)."""
    max_delay: float = 0.2
    """The largest delay, seconds (before jitter)."""
    max_retries: int = 16
    """Most ``overloaded`` replies retried within one predict (its deadline may stop it sooner)."""

    def delays(self, rng: random.Random | None = None) -> Iterator[float]:
        """The delays of one predict, in order, ``max_retries`` of them."""
        rng = rng or random
        for n in range(self.max_retries):
            base = min(self.min_delay * 2 ** n, self.max_delay)
            yield base + rng.uniform(0.0, base)


@dataclass(frozen=True)
class ClientOptions:
    """How a ``Client`` sends its queries."""

    timeout: float = 2.0
    """Seconds one attempt waits for its reply; a retry gets a fresh one, within
    ``predict_bound()``. Control queries (models, health, stats) wait this long too."""
    retries: int = 1
    """How many times a failed predict is sent again to a replica not tried yet, when the failure
    is worth it (timeout, replica gone, ``shutting_down``). An attempt that reached no replica
    costs no retry, nor does an ``overloaded`` one (see ``backoff``). 0: one attempt, never
    re-sent."""
    backoff: OverloadBackoff = field(default_factory=OverloadBackoff)
    """The schedule after ``overloaded`` replies."""
    discovery: bool = True
    """Spread predicts over the replicas found through their liveliness tokens (else: always the
    shared key, which zenoh routes to the nearest replica)."""

    def predict_bound(self) -> float:
        """The longest one predict takes, seconds: ``(retries + 2) × timeout`` (every attempt the
        budget allows plus one timeout of waiting for a replica to come back), or one
        ``timeout`` with retries off."""
        return self.timeout if self.retries == 0 else self.timeout * (self.retries + 2)
