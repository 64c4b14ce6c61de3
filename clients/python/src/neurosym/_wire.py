"""The runtime of the generated messages: how a field's JSON value becomes a Python value and back.

A message class lists its fields in ``__wire__`` as ``Spec``s; ``WireMessage.from_json`` and
``to_json`` walk them. Unknown JSON fields are ignored (a newer server may add some); a missing
required field, a wrong type or an unknown enum value is a ``DecodeError``.
"""

from __future__ import annotations

import dataclasses
import enum
from typing import Any, Callable

import numpy as np

from .errors import DecodeError


class Spec:
    """How one JSON value is decoded and encoded."""

    def __init__(self, decode: Callable[[Any], Any], encode: Callable[[Any], Any]):
        self.decode = decode
        self.encode = encode

    @staticmethod
    def optional(inner: Spec) -> Spec:
        """``inner`` or ``null``."""
        return Spec(lambda v: None if v is None else inner.decode(v),
                    lambda v: None if v is None else inner.encode(v))

    @staticmethod
    def list(inner: Spec) -> Spec:
        """A JSON array of ``inner`` values, as a ``list``."""
        def decode(v):
            if not isinstance(v, list):
                raise DecodeError(f"expected an array, got {type(v).__name__}")
            return [inner.decode(x) for x in v]
        return Spec(decode, lambda v: [inner.encode(x) for x in v])

    @staticmethod
    def array(shape: tuple[int | None, ...], dtype) -> Spec:
        """Nested JSON arrays of numbers as one ``numpy`` array of ``len(shape)`` axes; an axis
        with a number in ``shape`` has that fixed length (an empty array gets it too)."""
        def decode(v):
            try:
                a = np.asarray(v, dtype=dtype)
            except (TypeError, ValueError) as e:
                raise DecodeError(f"expected a {len(shape)}-d array of numbers: {e}") from None
            if a.size == 0 and a.ndim < len(shape):
                return np.zeros(a.shape + tuple(n or 0 for n in shape[a.ndim:]), dtype)
            if a.ndim != len(shape) or any(n is not None and n != m
                                           for n, m in zip(shape, a.shape)):
                raise DecodeError(f"expected an array of shape {shape}, got {a.shape}")
            return a
        return Spec(decode, lambda v: np.asarray(v).tolist())

    @staticmethod
    def ref(cls_thunk: Callable[[], type]) -> Spec:
        """A message or enum of the module (named lazily: classes may refer to later ones)."""
        return Spec(lambda v: cls_thunk().from_json(v),
                    lambda v: v.value if isinstance(v, enum.Enum) else v.to_json())


def _scalar(kinds: tuple[type, ...], name: str, convert: Callable[[Any], Any]) -> Spec:
    def decode(v):
        if isinstance(v, bool) and bool not in kinds:
            raise DecodeError(f"expected {name}, got a boolean")
        if not isinstance(v, kinds):
            raise DecodeError(f"expected {name}, got {type(v).__name__}")
        return convert(v)
    return Spec(decode, convert)


Spec.STR = _scalar((str,), "a string", str)
Spec.FLOAT = _scalar((int, float), "a number", float)
Spec.INT = _scalar((int,), "an integer", int)
Spec.BOOL = _scalar((bool,), "a boolean", bool)
Spec.ANY = Spec(lambda v: v, lambda v: v)


def decode_enum(cls: type[enum.Enum], value: Any) -> enum.Enum:
    """``cls(value)``; an unknown value is ``cls.OTHER`` where the enum has one (the wire's rule
    for agent kinds), else a ``DecodeError``."""
    try:
        return cls(value)
    except ValueError:
        other = getattr(cls, "OTHER", None)
        if other is not None and isinstance(value, str):
            return other
        raise DecodeError(f"unknown {cls.__name__} {value!r}") from None


class WireEnum(str, enum.Enum):
    """Base of the generated enums: members are their wire strings."""

    @classmethod
    def from_json(cls, value: Any):
        """Decodes a wire value: ``decode_enum`` (a ``DecodeError`` when unknown, or ``OTHER``
        where the enum has one)."""
        return decode_enum(cls, value)


class WireMessage:
    """Base of the generated message dataclasses."""

    __wire__: dict[str, Spec] = {}
    __one_of__ = False

    def __post_init__(self):
        if self.__one_of__:
            set_fields = [k for k in self.__wire__ if getattr(self, k) is not None]
            if len(set_fields) != 1:
                raise ValueError(f"{type(self).__name__}: exactly one of "
                                 f"{', '.join(self.__wire__)} must be set, got {set_fields}")

    @classmethod
    def from_json(cls, value: Any):
        """Decodes a parsed JSON object (a ``DecodeError`` when it does not fit)."""
        if not isinstance(value, dict):
            raise DecodeError(f"{cls.__name__}: expected an object, got {type(value).__name__}")
        if cls.__one_of__ and len([k for k in cls.__wire__ if k in value]) != 1:
            raise DecodeError(f"{cls.__name__}: expected one of {', '.join(cls.__wire__)}")
        kwargs = {}
        for f in dataclasses.fields(cls):
            if f.name not in value:
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                    raise DecodeError(f"{cls.__name__}: missing field {f.name!r}")
                continue
            try:
                kwargs[f.name] = cls.__wire__[f.name].decode(value[f.name])
            except DecodeError as e:
                raise DecodeError(f"{cls.__name__}.{f.name}: {e}") from None
        return cls(**kwargs)

    def to_json(self) -> dict[str, Any]:
        """This message as a dict for ``json.dumps`` (fields left ``None`` are left out)."""
        out = {}
        for name, spec in self.__wire__.items():
            v = getattr(self, name)
            if v is not None:
                out[name] = spec.encode(v)
        return out
