"""The service's zenoh key expressions (docs/protocol.md, section 2)."""

from __future__ import annotations

from .errors import InvalidName

PREFIX = "neurosym/v1"
#: The model every server serves under this name (an alias of its default model).
DEFAULT_MODEL = "default"
MODELS = f"{PREFIX}/models"
HEALTH = f"{PREFIX}/health"
STATS_ANY = f"{PREFIX}/stats/*"
ALIVE_ANY = f"{PREFIX}/alive/*"
QTC = f"{PREFIX}/qtc"


def valid_chunk(name: str) -> bool:
    """Whether ``name`` is one key chunk: not empty, none of ``/ * $ ? #``."""
    return bool(name) and not any(c in name for c in "/*$?#")


def check_chunk(name: str, what: str) -> str:
    """``name`` when it is one key chunk, else ``InvalidName``."""
    if not isinstance(name, str) or not valid_chunk(name):
        raise InvalidName(f"invalid {what} name {name!r}: a {what} name is one key chunk "
                          "without / * $ ? #")
    return name


def predict(model: str) -> str:
    """The shared predict key of ``model`` (zenoh routes it to the nearest replica)."""
    return f"{PREFIX}/predict/{check_chunk(model, 'model')}"


def replica_predict(zid: str, model: str) -> str:
    """The predict key of ``model`` on one replica."""
    return f"{PREFIX}/replica/{zid}/predict/{check_chunk(model, 'model')}"


def stats(zid: str) -> str:
    """The stats key of one replica."""
    return f"{PREFIX}/stats/{zid}"


def observe(stream: str) -> str:
    """Where a stream's frames are published."""
    return f"{PREFIX}/observe/{check_chunk(stream, 'stream')}"


def forecasts(stream: str) -> str:
    """Where the server publishes a stream's forecasts (``/error`` below it: its errors)."""
    return f"{PREFIX}/forecast/{check_chunk(stream, 'stream')}"


def zid_from_alive(key: str) -> str | None:
    """The replica's zenoh id in a liveliness token's key, ``None`` if it names none."""
    head, _, zid = str(key).rpartition("/")
    return zid if head == f"{PREFIX}/alive" and valid_chunk(zid) else None
