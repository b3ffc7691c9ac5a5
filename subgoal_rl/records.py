"""The JSON round trip of the result types, written once over their dataclass fields.

:func:`to_json` turns a dataclass into JSON-able values (field order kept, tuples as lists,
nested dataclasses as dicts); :func:`from_json` rebuilds it from the field types (lists back
to tuples, dicts back to nested dataclasses), ignoring keys that are not fields (values a
writer added for readers). A field whose metadata says ``omit_when_default`` is left out while
it has its default. Floats round-trip exactly through :mod:`json`.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

T = TypeVar("T")


def to_json(value: Any) -> Any:
    """``value`` as JSON-able data: dataclasses as dicts of their fields, tuples as lists.

    Args:
        value: a dataclass instance, or any value built of dicts, lists, tuples and scalars.

    Returns:
        The same data with dicts, lists and scalars only.
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            f.name: to_json(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if not _omitted(f, getattr(value, f.name))
        }
    if isinstance(value, Mapping):
        return {k: to_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_json(v) for v in value]
    return value


def from_json(cls: type[T], data: Mapping[str, Any]) -> T:
    """The inverse of :func:`to_json` for dataclass ``cls``, guided by its field types.

    Args:
        cls: the dataclass.
        data: what :func:`to_json` made of an instance (extra keys are ignored).

    Returns:
        The instance.

    Raises:
        KeyError: a field without a default is missing from ``data``.
    """
    hints = _hints(cls)
    kwargs = {
        f.name: _decode(hints[f.name], data[f.name])
        for f in dataclasses.fields(cls)  # type: ignore[arg-type]
        if f.init and (f.name in data or _required(f))
    }
    return cls(**kwargs)


def _omitted(f: dataclasses.Field[Any], value: Any) -> bool:
    """Whether a field marked ``omit_when_default`` has its default (it is left out of JSON).

    So a field added with an "off" default (an extension) leaves every earlier record, cache
    key and provenance byte-identical.
    """
    return bool(f.metadata.get("omit_when_default")) and value == f.default


def _hints(cls: type) -> dict[str, Any]:
    """The resolved field types of a dataclass (string annotations evaluated)."""
    return typing.get_type_hints(cls)


def _required(f: dataclasses.Field[Any]) -> bool:
    """Whether a field has no default (so its key must be in the data)."""
    return f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING


def _decode(hint: Any, value: Any) -> Any:
    """``value`` rebuilt as type ``hint`` says: tuples, nested dataclasses, optionals."""
    if value is None:
        return None
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in args if a is not type(None)]
        return _decode(options[0], value) if len(options) == 1 else value
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        return from_json(hint, value)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_decode(args[0], v) for v in value)
        if args:
            return tuple(_decode(a, v) for a, v in zip(args, value, strict=True))
        return tuple(value)
    if origin is list:
        return [_decode(args[0], v) for v in value] if args else list(value)
    if origin is dict:
        return {k: _decode(args[1], v) for k, v in value.items()} if args else dict(value)
    return value


def data_frame(
    owner: str, rows: Any, columns: typing.Sequence[str] | None = None, instead: str = ""
) -> Any:
    """A pandas DataFrame of ``rows`` (pandas is optional: imported here, when asked for).

    Args:
        owner: the method asking, as ``"Trial.to_frame"``, named in the error.
        rows: what ``pandas.DataFrame`` takes: a dict of columns, or a list of rows.
        columns: the column names of a list of rows.
        instead: what gives the same data without pandas, added to the error.

    Returns:
        The DataFrame.

    Raises:
        ModuleNotFoundError: pandas is not installed.
    """
    import importlib

    try:
        pandas = importlib.import_module("pandas")
    except ModuleNotFoundError:
        raise ModuleNotFoundError(
            f"{owner} needs pandas, which is not installed: pip install pandas (or the extra "
            f"test){'; ' + instead if instead else ''}"
        ) from None
    return pandas.DataFrame(rows, columns=columns)
