"""neurosym: the Python client of the neurosym pedestrian-forecast service.

>>> import neurosym
>>> with neurosym.Client.connect(connect=["tcp/127.0.0.1:7447"]) as client:
...     forecast = client.predict(snapshot, modes=3)

``Client`` (sync) and ``AsyncClient`` (asyncio) send scene snapshots as zenoh queries and return
typed messages (``neurosym.messages``, generated from the service's JSON Schemas) whose numeric
arrays are numpy arrays. See docs/client.md, "Python".
"""

from . import keys
from .aio import AsyncClient
from .client import Client
from .config import zenoh_config
from .errors import (BadRequest, DeadlineExceeded, DecodeError, ForeignError, Internal,
                     InvalidName, NeurosymError, NoReply, Overloaded, PayloadTooLarge,
                     QueryTimeout, ServerError, ShuttingDown, UnknownModel, UnsupportedVersion,
                     ZenohError)
from .messages import *  # noqa: F401,F403 (the wire messages)
from .messages import __all__ as _messages
from .options import ClientOptions, OverloadBackoff
from .scene import modes_arrays, snapshot
from .stream import Stream, StreamEvent

__version__ = "0.1.0"

__all__ = [
    "AsyncClient", "BadRequest", "Client", "ClientOptions", "DeadlineExceeded", "DecodeError",
    "ForeignError", "Internal", "InvalidName", "NeurosymError", "NoReply", "Overloaded",
    "OverloadBackoff", "PayloadTooLarge", "QueryTimeout", "ServerError", "ShuttingDown",
    "Stream", "StreamEvent", "UnknownModel", "UnsupportedVersion", "ZenohError", "keys",
    "modes_arrays", "snapshot", "zenoh_config", *_messages,
]
