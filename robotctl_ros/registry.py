"""Name -> class registries of the pluggable roles: plants, control laws, references, observers
and nominal models.

Each role is a Python entry-point group (``robotctl_ros.laws``, ``robotctl_ros.plants``, ...):
an installed distribution that declares ``NAME = module:Class`` in a group makes ``Class``
selectable as ``kind: NAME`` in a scenario, so a user's own package adds a law without forking
this one (docs/extending.md). This package declares its own classes the same way (``PLUGINS``
in setup.py). A class loads when its name is first asked for; the registry sets its ``kind`` to
the entry point's name, and refuses a class that is not of the role's base class, a name two
distributions declare, or a class that declares a different ``kind`` itself.

A YAML section ``{kind: NAME, ...}`` selects the class registered as NAME; the remaining keys of
the section are validated against that class's ``Params`` schema.
"""
from __future__ import annotations

from collections.abc import Mapping
from importlib.metadata import EntryPoint, entry_points
from typing import Any, Generic, TypeVar

from robotctl_ros.params import ParameterError, build

T = TypeVar("T")

#: the entry-point group of each role (``robotctl_ros.<role>``)
GROUP_PREFIX = "robotctl_ros."


class Registry(Generic[T]):
    """The classes of one role (``what``) declared in entry-point group ``robotctl_ros.<role>``;
    each must subclass ``base``."""

    def __init__(self, what: str, role: str, base: type[T]):
        self.what = what
        self.group = GROUP_PREFIX + role
        self.base = base
        self._points: dict[str, EntryPoint] | None = None
        self._classes: dict[str, type[T]] = {}

    def _entry_points(self) -> dict[str, EntryPoint]:
        if self._points is None:
            points: dict[str, EntryPoint] = {}
            for ep in entry_points(group=self.group):
                other = points.get(ep.name)
                if other is not None and other.value != ep.value:
                    raise ParameterError(self.group, f"{self.what} '{ep.name}' is declared "
                                         f"twice: {other.value} and {ep.value}; uninstall "
                                         "one of the distributions or rename its entry point")
                points[ep.name] = ep
            if not points:
                raise ParameterError(self.group, f"no {self.what} declared in entry-point "
                                     f"group {self.group!r}: is robotctl_ros installed "
                                     "(pip install -e . or colcon build, then source it)?")
            self._points = points
        return self._points

    def names(self) -> list[str]:
        return sorted(self._entry_points())

    def entry_point(self, name: str) -> EntryPoint:
        """Where class ``name`` comes from (``module:Class``)."""
        return self._entry_points()[name]

    def get(self, name: str, key: str = "kind") -> type[T]:
        """The class declared as ``name``, or a ParameterError naming ``key`` that says what is
        known (or why the class did not load)."""
        cls = self._classes.get(name)
        if cls is not None:
            return cls
        ep = self._entry_points().get(name)
        if ep is None:
            raise ParameterError(key, f"unknown {self.what} {name!r}; known: {self.names()} "
                                 f"(one declared by another package is known once that "
                                 f"package is installed: docs/extending.md)")
        try:
            cls = ep.load()
        except Exception as err:  # a broken plugin names itself, the others keep working
            raise ParameterError(key, f"{self.what} {name!r} ({ep.value}, entry-point group "
                                 f"{self.group}) failed to import: {type(err).__name__}: "
                                 f"{err}") from None
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            raise ParameterError(key, f"{self.what} {name!r} ({ep.value}) is not a subclass "
                                 f"of {self.base.__module__}.{self.base.__qualname__}")
        declared = cls.__dict__.get("kind")
        if declared is not None and declared != name:
            raise ParameterError(key, f"{self.what} {name!r} ({ep.value}) declares kind "
                                 f"{declared!r}: make the entry point's name and the class's "
                                 "kind agree")
        cls.kind = name  # type: ignore[attr-defined]
        self._classes[name] = cls
        return cls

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
