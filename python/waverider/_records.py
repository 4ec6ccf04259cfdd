"""Result objects: attribute access over the library's serialised structures."""

from __future__ import annotations

import copy
from typing import Any, Dict, Iterator, List, Mapping

import numpy as np


def _wrap(value: Any) -> Any:
    if isinstance(value, dict):
        return Record(value)
    if isinstance(value, list) and value and isinstance(value[0], dict):
        return [Record(v) for v in value]
    return value


class Record(Mapping[str, Any]):
    """A result of the workbench: its fields as attributes (``r.final_altitude_error_m``)
    and as keys (``r["case"]``); nested tables are records too.

    The fields and their names are those of the library's structure (and of the CLI's
    ``--json`` output), units in the names (``_m``, ``_deg``, ``_s``). ``to_dict()`` gives
    plain dicts and lists, ready for ``json.dump`` or ``pandas``.
    """

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[str, Any]):
        object.__setattr__(self, "_data", dict(data))

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            # Private and special names are never fields (copy and pickle look them up on
            # an instance whose `_data` is not set yet).
            raise AttributeError(name)
        try:
            return _wrap(self._data[name])
        except KeyError:
            raise AttributeError(
                f"{type(self).__name__} has no field {name!r} (fields: {', '.join(self._data)})"
            ) from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is read-only")

    def __getitem__(self, key: str) -> Any:
        return _wrap(self._data[key])

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __dir__(self) -> List[str]:
        return sorted(set(super().__dir__()) | set(self._data))

    def __reduce__(self) -> Any:
        return (type(self), (self._data,))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Record) and type(self) is type(other) and self._data == other._data

    __hash__ = None  # type: ignore[assignment]

    def to_dict(self) -> Dict[str, Any]:
        """The fields as plain (deep-copied) dicts, lists and numbers."""
        return copy.deepcopy(self._data)

    def __repr__(self) -> str:
        shown = []
        for k, v in self._data.items():
            if isinstance(v, (dict, list)):
                shown.append(f"{k}=…")
            else:
                shown.append(f"{k}={v!r}")
            if len(shown) == 8:
                shown.append("…")
                break
        return f"{type(self).__name__}({', '.join(shown)})"


def complex_array(values: List[Mapping[str, float]]) -> np.ndarray:
    """``[{"re": …, "im": …}, …]`` as a complex128 array."""
    return np.array([complex(v["re"], v["im"]) for v in values], dtype=np.complex128)
