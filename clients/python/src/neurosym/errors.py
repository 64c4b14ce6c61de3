"""The client's exceptions: one class per server error code, and the client-side failures.

Every exception derives from ``NeurosymError``. A server's ``ErrorReply`` raises the
``ServerError`` subclass of its code (``BadRequest``, ``UnknownModel``, ``Overloaded``, ...),
which carries ``code``, ``message`` and ``request_id``. Which of them the client sends again is
the retry policy's (``neurosym.retry``).
"""

from __future__ import annotations


class NeurosymError(Exception):
    """Any failure of a call to the service."""

    #: A short, stable name of the outcome, for counting (as the Rust client's ``label()``).
    label = "error"


class ServerError(NeurosymError):
    """The server answered with an ``ErrorReply``."""

    code = "server"

    def __init__(self, message: str, request_id: str = ""):
        super().__init__(f"server replied {self.code}: {message}")
        self.message = message
        self.request_id = request_id

    @property
    def label(self) -> str:  # type: ignore[override]
        return self.code


def _code(name: str, code: str, doc: str) -> type[ServerError]:
    return type(name, (ServerError,), {"code": code, "__doc__": doc, "__module__": __name__})


BadRequest = _code("BadRequest", "bad_request",
                   "The request could not be decoded, or broke a limit or a rule: fix it.")
UnknownModel = _code("UnknownModel", "unknown_model",
                     "No model of that name is loaded (``Client.models()`` lists those that are).")
Overloaded = _code("Overloaded", "overloaded",
                   "The server's queue is full: retried after a backoff, on another replica.")
Internal = _code("Internal", "internal", "A bug or a failed forward pass on the server.")
UnsupportedVersion = _code("UnsupportedVersion", "unsupported_version",
                           "The message's ``version`` is not one the server speaks.")
PayloadTooLarge = _code("PayloadTooLarge", "payload_too_large",
                        "The payload is larger than the server's ``max_payload_bytes``.")
ShuttingDown = _code("ShuttingDown", "shutting_down",
                     "The server is draining before exit: retried on another replica.")
DeadlineExceeded = _code("DeadlineExceeded", "deadline_exceeded",
                         "The request's deadline passed while it was queued, so it was not run "
                         "(never retried).")


#: The exception class of every server error code.
SERVER_ERRORS: dict[str, type[ServerError]] = {
    cls.code: cls
    for cls in (BadRequest, UnknownModel, Overloaded, Internal, UnsupportedVersion,
                PayloadTooLarge, ShuttingDown, DeadlineExceeded)
}


def server_error(code: str, message: str, request_id: str = "") -> ServerError:
    """The exception for an ``ErrorReply`` with ``code``."""
    cls = SERVER_ERRORS.get(code)
    if cls is None:
        raise DecodeError(f"unknown error code {code!r} in an error reply: {message}")
    return cls(message, request_id)


class QueryTimeout(NeurosymError, TimeoutError):
    """No reply arrived within the timeout."""

    label = "timeout"

    def __init__(self, key: str, timeout: float):
        super().__init__(f"no reply on {key} within {timeout * 1000:.0f} ms")
        self.key = key
        self.timeout = timeout


class NoReply(NeurosymError):
    """The query ended with no reply: no server is running, none is reachable through this zenoh
    session, or the replica has just gone."""

    label = "lost"

    def __init__(self, key: str):
        super().__init__(f"no reply on {key}: no server answered (none is running, or none is "
                         "reachable through this zenoh session; see connect= and mode=)")
        self.key = key


class DecodeError(NeurosymError, ValueError):
    """A reply (or a message given to ``from_json``) that does not fit its schema."""

    label = "decode"


class ForeignError(NeurosymError):
    """An error reply that is not a neurosym ``ErrorReply`` (zenoh itself, or a foreign
    queryable)."""

    label = "foreign"


class InvalidName(NeurosymError, ValueError):
    """A model or stream name that is not one key chunk (empty, or with ``/ * $ ? #``)."""

    label = "invalid_name"


class ZenohError(NeurosymError):
    """A zenoh call failed (opening the session, declaring, sending a query)."""

    label = "zenoh"
