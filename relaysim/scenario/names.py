"""Rules for names and free text in a scenario: the scenario name (one directory
component), node names (probes, orbiters) and descriptions.

Each rule returns why a string is unacceptable, or None; ``NAME_RULES`` maps a key's
``rule`` to its function and the text the key table shows.
"""

from __future__ import annotations

import unicodedata

SCENARIO_NAME_MAX = 100
"""Longest scenario name [characters] (a directory name, with room for ``-sweep``)."""
NODE_NAME_MAX = 64
"""Longest node name [characters]; a probe-layout prefix leaves room for the number."""
TEXT_MAX = 10000
"""Longest free text (``description``) [characters]."""
NODE_SEPARATORS = '>|,"/\\'
"""Characters our outputs use around node names: routes ``a > b``, Markdown table cells,
comma and space separated lists, paths."""


def _control_char(text: str) -> str | None:
    for ch in text:
        if unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp"):
            return f"contains the control character U+{ord(ch):04X}"
    return None


def scenario_name_problem(name: str) -> str | None:
    """Why ``name`` is not a scenario name (one directory component), or None.

    A name is non-empty, at most :data:`SCENARIO_NAME_MAX` characters, not ``.`` or ``..``,
    without a path separator, a leading dot, control characters or outer white space.

    Parameters
    ----------
    name : str
        The candidate name.

    Returns
    -------
    str or None
        The first problem found, as a phrase following the name ("is empty"), or None.
    """
    if not name:
        return "is empty"
    if len(name) > SCENARIO_NAME_MAX:
        return f"is {len(name)} characters long (at most {SCENARIO_NAME_MAX})"
    if "/" in name or "\\" in name:
        return "contains a path separator ('/' or '\\'): a name is one directory, not a path"
    if name in (".", ".."):
        return f"{name!r} is a directory reference, not a name"
    if name.startswith("."):
        return "starts with a dot (a hidden directory)"
    if name.strip() != name:
        return "has leading or trailing white space"
    return _control_char(name)


def node_name_problem(name: str, prefix: bool = False) -> str | None:
    """Why ``name`` is not a node (probe or orbiter) name, or None.

    A node name is one word of at most :data:`NODE_NAME_MAX` characters, without white
    space, control characters or any of :data:`NODE_SEPARATORS`, and not ``earth`` (any
    case: the Earth node).

    Parameters
    ----------
    name : str
        The candidate name.
    prefix : bool, default False
        Check a probe-layout prefix instead: may be empty, 8 characters shorter, may be
        "earth".

    Returns
    -------
    str or None
        The first problem found, as a phrase following the name, or None.
    """
    limit = NODE_NAME_MAX - 8 if prefix else NODE_NAME_MAX
    if not name and not prefix:
        return "is empty"
    if len(name) > limit:
        return f"is {len(name)} characters long (at most {limit})"
    if any(ch.isspace() for ch in name):
        return "contains white space (node names are single words, listed space-separated)"
    bad = [ch for ch in NODE_SEPARATORS if ch in name]
    if bad:
        return f"contains {bad[0]!r}, which the outputs use between node names (routes 'a > b')"
    if not prefix and name.lower() == "earth":
        return "is reserved for the Earth node"
    return _control_char(name)


def text_problem(text: str) -> str | None:
    """Why ``text`` is not acceptable free text (too long), or None.

    Parameters
    ----------
    text : str
        The candidate text.

    Returns
    -------
    str or None
        A phrase following the text, or None if it has at most :data:`TEXT_MAX` characters.
    """
    return f"is {len(text)} characters long (at most {TEXT_MAX})" if len(text) > TEXT_MAX else None


NAME_RULES = {
    "scenario": (
        scenario_name_problem,
        f"a name: 1-{SCENARIO_NAME_MAX} chars, no / \\\\, not . or .., no leading dot",
    ),
    "node": (
        lambda s: node_name_problem(s),
        f'one word, 1-{NODE_NAME_MAX} chars, none of > \\| , " / \\\\, not earth',
    ),
    "prefix": (lambda s: node_name_problem(s, prefix=True), "as a node name, may be empty"),
    "text": (text_problem, f"at most {TEXT_MAX} chars"),
}
"""Rules for str keys (``Key.rule``): rule -> (problem function, text for the key table)."""


__all__ = ["NAME_RULES", "node_name_problem", "scenario_name_problem", "text_problem"]
