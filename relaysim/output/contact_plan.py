"""ION (Interplanetary Overlay Network) contact plans: writer and parser.

Format (ionrc(5), ION-DTN gh-pages/docs/man/ici/ionrc.md; parsed by ionadmin):

    a contact +<start_s> +<stop_s> <from_node> <to_node> <xmit_rate_bytes_per_s>
    a range   +<start_s> +<stop_s> <one_node> <other_node> <owlt_s>

Times "+ss" are whole seconds after ION's reference time (our t = 0); the rate is in
BYTES per second (ionadmin reads it with strtol: an integer); the range is the one-way
light time in whole light seconds (read with atoi). Contacts are one-directional, so
each window gives two contacts (orbiter -> probe and probe -> orbiter). A range whose
first node number is lower than the second also declares the reverse direction, so one
range per window is written, lower node number first.

Rounding (conservative, never promising more than the geometry gives):
- start time rounded up, stop time rounded down to whole seconds; windows shorter
  than that (stop <= start after rounding) are left out;
- rate_bps / 8 rounded down to whole bytes/s;
- OWLT rounded up to whole seconds (ION's integer resolution: every sub-second light
  time of a small-body network is written as 1 s).

Node numbers (CBHE ipn node numbers): Earth 1, orbiters 10, 11, ..., probes 100, 101, ...
in the order given (:func:`ion_node_numbers`).

Earth (:func:`write_ion_earth_links`): the network model has one orbiter -> Earth
downlink, always up, at ``earth.link_rate_kbps``, and no Earth -> orbiter uplink; so each
orbiter gets one contact to node 1 over its whole trajectory, and no reverse contact.
Earth's distance is not a scenario quantity (the network model gives that hop no light
time), so the range to node 1 is a placeholder, stated in a comment line of the plan.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TextIO

Contact = tuple[str, str, float, float]  # (orbiter, probe, start_s, end_s)


@dataclass(frozen=True)
class IonContact:
    """One ``a contact`` line (one direction).

    Parameters
    ----------
    start_s, stop_s : int
        Whole seconds after t = 0 [s].
    from_node, to_node : int
        ION node numbers, sender first.
    rate_bytes_s : int
        Transmission rate [byte/s].
    """

    start_s: int
    stop_s: int
    from_node: int
    to_node: int
    rate_bytes_s: int


@dataclass(frozen=True)
class IonRange:
    """One ``a range`` line.

    Parameters
    ----------
    start_s, stop_s : int
        Whole seconds after t = 0 [s].
    from_node, to_node : int
        ION node numbers (written lower first: the range then holds both ways).
    owlt_s : int
        One-way light time, whole seconds [s].
    """

    start_s: int
    stop_s: int
    from_node: int
    to_node: int
    owlt_s: int


@dataclass(frozen=True)
class ContactPlan:
    """A parsed contact plan.

    Parameters
    ----------
    contacts : list of IonContact
        The ``a contact`` lines, in file order.
    ranges : list of IonRange
        The ``a range`` lines, in file order.
    skipped : list of tuple[int, str]
        (line number, text) of the other commands.
    """

    contacts: list[IonContact]
    ranges: list[IonRange]
    skipped: list[tuple[int, str]]


def ion_node_numbers(
    orbiters: Sequence[str], probes: Sequence[str], earth: str | None = "earth"
) -> dict[str, int]:
    """Node numbers: Earth 1, orbiters 10.., probes 100.. (in the given order).

    Parameters
    ----------
    orbiters : sequence of str
        Orbiter names (at most 90).
    probes : sequence of str
        Probe names.
    earth : str or None, default "earth"
        The Earth node's name; None: no Earth node.

    Returns
    -------
    dict of str to int
        Node name -> CBHE ipn node number.

    Raises
    ------
    ValueError
        If the names are not unique or there are more than 90 orbiters.
    """
    names = ([earth] if earth else []) + list(orbiters) + list(probes)
    if len(set(names)) != len(names):
        raise ValueError(f"node names must be unique, got {names}")
    if len(orbiters) > 90:
        raise ValueError(f"at most 90 orbiters can be numbered 10..99, got {len(orbiters)}")
    out = {earth: 1} if earth else {}
    out.update({name: 10 + i for i, name in enumerate(orbiters)})
    out.update({name: 100 + i for i, name in enumerate(probes)})
    return out


def _per_contact(value, contacts: Sequence[Contact], what: str) -> list[float]:
    if isinstance(value, Mapping):
        try:
            return [float(value[(o, p)]) for o, p, _, _ in contacts]
        except KeyError as exc:
            raise KeyError(f"{what} has no entry for pair {exc.args[0]!r}") from None
    if isinstance(value, (int, float)):
        return [float(value)] * len(contacts)
    values = [float(v) for v in value]
    if len(values) != len(contacts):
        raise ValueError(f"{what} has {len(values)} values for {len(contacts)} contacts")
    return values


def write_ion_contact_plan(
    fh: TextIO,
    contacts: Sequence[Contact],
    rates_bps,
    owlt_s,
    node_numbers: Mapping[str, int],
) -> int:
    """Write ``a contact`` / ``a range`` lines for ``contacts`` to the open text file fh.

    Rounding as in the module docstring; a window shorter than a whole second is left out.

    Parameters
    ----------
    fh : text file
        Open for writing.
    contacts : sequence of tuple[str, str, float, float]
        (orbiter, probe, start_s, end_s) [s after t = 0].
    rates_bps : float, mapping or sequence
        Link rate [bit/s]: one float, a mapping (orbiter, probe) -> rate, or a sequence
        aligned with ``contacts`` (same in both directions).
    owlt_s : float, mapping or sequence
        One-way light time [s], same three forms (``relaysim run`` gives each link's mean
        range while visible / c).
    node_numbers : mapping of str to int
        Node name -> number (:func:`ion_node_numbers`).

    Returns
    -------
    int
        Windows written (each gives 2 contacts and 1 range).

    Raises
    ------
    KeyError
        If a pair has no rate or light time, or a node no number.
    ValueError
        If a rate is below 8 bit/s, or a sequence does not match ``contacts``.
    """
    rates = _per_contact(rates_bps, contacts, "rates_bps")
    owlts = _per_contact(owlt_s, contacts, "owlt_s")
    fh.write("# ION contact plan written by relaysim (times: s after the scenario start)\n")
    fh.write("# nodes: " + ", ".join(f"{n}={k}" for k, n in sorted(node_numbers.items())) + "\n")
    n = 0
    for (orb, probe, t_start, t_end), rate, owlt in zip(contacts, rates, owlts, strict=True):
        start, stop = math.ceil(t_start), math.floor(t_end)
        if stop <= start:
            continue
        try:
            a, b = node_numbers[orb], node_numbers[probe]
        except KeyError as exc:
            raise KeyError(f"node_numbers has no number for {exc.args[0]!r}") from None
        rate_bytes = int(math.floor(rate / 8.0))
        if rate_bytes <= 0:
            raise ValueError(f"rate {rate} bit/s of {orb}-{probe} is below 8 bit/s")
        fh.write(f"a contact +{start} +{stop} {a} {b} {rate_bytes}\n")
        fh.write(f"a contact +{start} +{stop} {b} {a} {rate_bytes}\n")
        lo, hi = min(a, b), max(a, b)
        fh.write(f"a range +{start} +{stop} {lo} {hi} {max(int(math.ceil(owlt)), 0)}\n")
        n += 1
    return n


def write_ion_earth_links(
    fh: TextIO,
    spans_s: Mapping[str, tuple[float, float]],
    rate_bps: float,
    owlt_s: float,
    node_numbers: Mapping[str, int],
    earth: str = "earth",
) -> int:
    """Write each orbiter's downlink to Earth: one ``a contact`` orbiter -> Earth and one
    ``a range`` (Earth's node number first) per orbiter, after a comment line that states
    the OWLT placeholder.

    Rounding as for :func:`write_ion_contact_plan`.

    Parameters
    ----------
    fh : text file
        Open for writing.
    spans_s : mapping of str to tuple[float, float]
        Orbiter -> (start_s, end_s) [s after t = 0] when its Earth link is up (the model's
        link is always up: the orbiter's whole trajectory).
    rate_bps : float
        Downlink rate [bit/s], finite and >= 8.
    owlt_s : float
        One-way light time to Earth [s], a placeholder (Earth's distance is not a
        scenario quantity); finite and >= 0.
    node_numbers : mapping of str to int
        Node name -> number, Earth's included.
    earth : str, default "earth"
        The Earth node's name.

    Returns
    -------
    int
        Contacts written.

    Raises
    ------
    ValueError
        If ``rate_bps`` or ``owlt_s`` is out of range.
    KeyError
        If an orbiter (or Earth) has no node number.
    """
    if not (math.isfinite(rate_bps) and rate_bps >= 8.0):
        raise ValueError(f"earth rate {rate_bps} bit/s: must be finite and >= 8 bit/s")
    if not (math.isfinite(owlt_s) and owlt_s >= 0.0):
        raise ValueError(f"earth owlt {owlt_s} s: must be finite and >= 0")
    e = node_numbers[earth]
    rate_bytes = int(math.floor(rate_bps / 8.0))
    owlt = int(math.ceil(owlt_s))
    fh.write(
        f"# {earth} (node {e}): orbiter -> {earth} downlink, always up, {rate_bytes} B/s; no "
        f"uplink is modelled. OWLT {owlt} s is a PLACEHOLDER: Earth's distance is not a "
        "scenario quantity (the network model gives this hop no light time)\n"
    )
    n = 0
    for orb, (t_start, t_end) in spans_s.items():
        start, stop = math.ceil(t_start), math.floor(t_end)
        if stop <= start:
            continue
        try:
            o = node_numbers[orb]
        except KeyError:
            raise KeyError(f"node_numbers has no number for {orb!r}") from None
        fh.write(f"a contact +{start} +{stop} {o} {e} {rate_bytes}\n")
        fh.write(f"a range +{start} +{stop} {min(o, e)} {max(o, e)} {owlt}\n")
        n += 1
    return n


def _rel_time(token: str, line_no: int) -> int:
    if not token.startswith("+"):
        raise ValueError(f"line {line_no}: only relative times '+ss' are supported, got {token}")
    return int(token[1:])


def read_ion_contact_plan(fh: TextIO) -> ContactPlan:
    """Parse ``a contact`` and ``a range`` lines from the open text file fh.

    Comments (#) and blank lines are ignored; other commands are kept in ``skipped``.

    Parameters
    ----------
    fh : text file
        Open for reading.

    Returns
    -------
    ContactPlan
        The contacts, ranges and skipped lines.

    Raises
    ------
    ValueError
        Naming the line number, for a malformed contact/range line, a time that is not
        relative ("+ss"), or a stop time not later than the start.
    """
    contacts, ranges, skipped = [], [], []
    for line_no, raw in enumerate(fh, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        tok = line.split()
        if len(tok) >= 7 and tok[0] == "a" and tok[1] in ("contact", "range"):
            try:
                start, stop = _rel_time(tok[2], line_no), _rel_time(tok[3], line_no)
                a, b, value = int(tok[4]), int(tok[5]), int(tok[6])
            except ValueError as exc:
                raise ValueError(f"line {line_no}: malformed {tok[1]}: {line!r} ({exc})") from None
            if stop <= start:
                raise ValueError(f"line {line_no}: stop time must be later than start time")
            if tok[1] == "contact":
                contacts.append(IonContact(start, stop, a, b, value))
            else:
                ranges.append(IonRange(start, stop, a, b, value))
        else:
            skipped.append((line_no, line))
    return ContactPlan(contacts, ranges, skipped)


__all__ = [
    "IonContact",
    "IonRange",
    "ContactPlan",
    "ion_node_numbers",
    "write_ion_contact_plan",
    "write_ion_earth_links",
    "read_ion_contact_plan",
]
