"""The zenoh flags the example scripts share (those of zenoh's own examples and the Rust CLI),
and a ``neurosym.Client`` made from them."""

import argparse
import os

import neurosym


def add_zenoh_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--timeout", type=float, default=2.0, help="seconds per attempt")
    p.add_argument("-c", "--config", help="zenoh configuration file (JSON5)")
    p.add_argument("-m", "--mode", choices=["peer", "client", "router"])
    p.add_argument("-e", "--connect", action="append", default=[], help="endpoint to connect to")
    p.add_argument("-l", "--listen", action="append", default=[], help="endpoint to listen on")
    p.add_argument("--no-multicast-scouting", action="store_true")
    p.add_argument("--cfg", action="append", default=[], metavar="KEY:VALUE",
                   help="any other zenoh setting, VALUE in JSON5 (repeatable, applied last)")
    p.add_argument("--password-file", default=os.environ.get("NEUROSYM_ZENOH_PASSWORD_FILE"),
                   help="file holding the zenoh user/password password [env: "
                        "NEUROSYM_ZENOH_PASSWORD_FILE]; else $NEUROSYM_ZENOH_PASSWORD")


def client_from(args: argparse.Namespace) -> neurosym.Client:
    """A client with the session the flags describe."""
    settings = dict(item.split(":", 1) for item in args.cfg)
    conf = neurosym.zenoh_config(
        config_file=args.config, mode=args.mode, connect=args.connect, listen=args.listen,
        multicast_scouting=False if args.no_multicast_scouting else None,
        password_file=args.password_file, settings=settings)
    return neurosym.Client.connect(conf, neurosym.ClientOptions(timeout=args.timeout))
