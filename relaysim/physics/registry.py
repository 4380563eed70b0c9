"""The one registry lookup: ``lookup(registry, name, what)``.

Every choice a user makes by name (body, gravity model, integrator, time tag, fix
method, drop and scheduling policies, routing, fidelity, relay method, export formats)
is a key of a module-level dict, and every lookup goes through :func:`lookup`, so an
unknown name always raises the same :class:`UnknownNameError`, whose message lists the
valid names. The scenario loader's ``choices`` are derived from the same dicts.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TypeVar

V = TypeVar("V")


class UnknownNameError(KeyError, ValueError):
    """A name that is not in a registry.

    A subclass of both KeyError (a failed mapping lookup) and ValueError (a bad argument
    value), so callers catching either keep working.

    Parameters
    ----------
    what : str
        What was looked up ("gravity model", "drop policy", ...).
    name : object
        The name given.
    valid : iterable of str
        The registry's names (stored sorted).

    Attributes
    ----------
    what : str
        What was looked up ("gravity model", "drop policy", ...).
    name : object
        The name given.
    valid : tuple of str
        The registry's names, sorted.
    """

    def __init__(self, what: str, name: object, valid: Iterable[str]):
        self.what, self.name, self.valid = what, name, tuple(sorted(valid))
        super().__init__(f"unknown {what} {name!r}; valid: {', '.join(self.valid)}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


def lookup(registry: Mapping[str, V], name: object, what: str) -> V:
    """``registry[name]``, or :class:`UnknownNameError` listing the valid names of ``what``.

    Parameters
    ----------
    registry : Mapping[str, V]
        The names and what they stand for.
    name : object
        The name to look up (a non-string, e.g. from a bad scenario value, is unknown).
    what : str
        What the registry holds, for the message ("gravity model").

    Returns
    -------
    V
        The registered value.
    """
    try:
        return registry[name]  # type: ignore[index]
    except (KeyError, TypeError):
        raise UnknownNameError(what, name, registry) from None


__all__ = ["UnknownNameError", "lookup"]
