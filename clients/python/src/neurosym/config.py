"""``zenoh_config``: a zenoh session configuration from the flags the Rust CLI takes."""

from __future__ import annotations

import json
import os
import pathlib
from typing import Iterable

import zenoh


def zenoh_config(*, config_file: str | os.PathLike | None = None, mode: str | None = None,
                 connect: Iterable[str] = (), listen: Iterable[str] = (),
                 multicast_scouting: bool | None = None, password: str | None = None,
                 password_file: str | os.PathLike | None = None,
                 settings: dict[str, str] | None = None) -> zenoh.Config:
    """A ``zenoh.Config``: ``config_file`` (JSON5) or zenoh's defaults (a peer with multicast
    scouting on), then ``mode`` (``peer``, ``client``, ``router``), ``connect`` and ``listen``
    endpoints (``tcp/127.0.0.1:7447``), ``multicast_scouting``, the user/password password
    (``password``, else the file ``password_file``, else ``$NEUROSYM_ZENOH_PASSWORD_FILE`` or
    ``$NEUROSYM_ZENOH_PASSWORD``; never a command-line argument), and any other ``settings``
    (key → JSON5 value), applied last."""
    conf = zenoh.Config.from_file(str(config_file)) if config_file else zenoh.Config()
    if mode:
        conf.insert_json5("mode", json.dumps(mode))
    connect, listen = list(connect), list(listen)
    if connect:
        conf.insert_json5("connect/endpoints", json.dumps(connect))
    if listen:
        conf.insert_json5("listen/endpoints", json.dumps(listen))
    if multicast_scouting is not None:
        conf.insert_json5("scouting/multicast/enabled", json.dumps(multicast_scouting))
    secret = _password(password, password_file)
    if secret is not None:
        conf.insert_json5("transport/auth/usrpwd/password", json.dumps(secret))
    for key, value in (settings or {}).items():
        conf.insert_json5(key, value)
    return conf


def _password(password, password_file) -> str | None:
    if password is not None:
        return password
    path = password_file or os.environ.get("NEUROSYM_ZENOH_PASSWORD_FILE")
    if path:
        return pathlib.Path(path).read_text().rstrip("\r\n")
    return os.environ.get("NEUROSYM_ZENOH_PASSWORD")
