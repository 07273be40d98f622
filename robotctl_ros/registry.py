"""Name -> class registries for plants, control laws and references.

A YAML section ``{kind: NAME, ...}`` selects the class registered as NAME; the remaining keys of
the section are validated against that class's ``Params`` schema.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Generic, TypeVar

from robotctl_ros.params import ParameterError, build

T = TypeVar("T")


class Registry(Generic[T]):
    """Classes of one role (``what``), each registered under a unique name."""

    def __init__(self, what: str):
        self.what = what
        self._classes: dict[str, type[T]] = {}

    def register(self, name: str) -> Callable[[type[T]], type[T]]:
        def deco(cls: type[T]) -> type[T]:
            if name in self._classes:
                raise ValueError(f"{self.what} '{name}' registered twice")
            self._classes[name] = cls
            cls.kind = name  # type: ignore[attr-defined]
            return cls
        return deco

    def names(self) -> list[str]:
        return sorted(self._classes)

    def get(self, name: str, key: str = "kind") -> type[T]:
        try:
            return self._classes[name]
        except KeyError:
            raise ParameterError(key, f"unknown {self.what} {name!r}; known: {self.names()}") \
                from None

    def build_section(self, flat: Mapping[str, Any], section: str, used: set[str],
                      default_kind: str | None = None) -> tuple[type[T], Any]:
        """The class selected by ``<section>.kind`` and its validated ``Params``."""
        key = f"{section}.kind"
        kind = flat.get(key, default_kind)
        if kind is None:
            raise ParameterError(key, f"missing; choose a {self.what} from {self.names()}")
        if not isinstance(kind, str):
            raise ParameterError(key, f"expected a string, got {kind!r}")
        used.add(key)
        cls = self.get(kind, key)
        return cls, build(cls.Params, flat, section + ".", used)  # type: ignore[attr-defined]
