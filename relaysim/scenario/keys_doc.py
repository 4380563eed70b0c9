"""The Markdown table of every scenario key (``relaysim keys``, scenarios/README.md)."""

from __future__ import annotations

from .keys import ARRAYS, REQUIRED, TABLES, TOP, Key


def _default_text(key: Key) -> str:
    if key.default is REQUIRED:
        return "required"
    if key.default is None:
        return "—"
    if isinstance(key.default, bool):
        return str(key.default).lower()
    if isinstance(key.default, str):
        return f'"{key.default}"'
    if isinstance(key.default, tuple):  # strs
        return "[" + ", ".join(f'"{v}"' for v in key.default) + "]"
    return f"{key.default:g}" if isinstance(key.default, float) else str(key.default)


def keys_markdown() -> str:
    """A Markdown table of every key (for scenarios/README.md: ``relaysim keys``).

    Returns
    -------
    str
        Columns key, type, default, accepted, meaning; one row per key, top level first,
        then tables, then arrays of tables (``orbiters[].name``); a list of names has the
        type "list of a \\| b" and a default such as ``[]``; ends in a newline.
    """
    rows = [
        "| key | type | default | accepted | meaning |",
        "| --- | --- | --- | --- | --- |",
    ]
    sections = [("", TOP)] + [(f"{t}.", s) for t, s in TABLES.items()]
    sections += [(f"{t}[].", s) for t, s in ARRAYS.items()]
    for prefix, spec in sections:
        for name, key in spec.items():
            kind = key.kind if not key.choices else " \\| ".join(key.choices)
            kind = f"list of {kind}" if key.kind == "strs" else kind
            doc = key.doc.replace("|", "\\|")
            accepted = key.range_text() if key.rule else key.range_text().replace("|", "\\|")
            rows.append(
                f"| `{prefix}{name}` | {kind} | {_default_text(key)} | {accepted} | {doc} |"
            )
    return "\n".join(rows) + "\n"


__all__ = ["keys_markdown"]
