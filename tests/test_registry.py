"""One registry lookup (relaysim.physics.registry) and scenario choices that are the
registries' own names."""

import pytest

from relaysim.estimation.navigation_config import ESTIMABLE, FILTER_NAMES, NAV_FRAMES
from relaysim.estimation.trilateration import FIX_METHODS, trilaterate
from relaysim.network.engine import FIDELITIES
from relaysim.network.policies import DROP_POLICIES, SCHEDULING_POLICIES
from relaysim.network.ranging import SCHEDULES, RangingConfig
from relaysim.output.ccsds import FORMATS
from relaysim.output.tables import TABLE_FORMATS
from relaysim.physics.body import catalogue_body
from relaysim.physics.fields import COMPARE_GRAVITY, GRAVITY_CHOICES
from relaysim.physics.gravity import gravity_model
from relaysim.physics.lighttime import TIME_TAGS, time_tag_offset_s
from relaysim.physics.propagate import FRAMES, INTEGRATORS, PropagationSettings, propagate
from relaysim.physics.real_bodies import BODIES
from relaysim.physics.registry import UnknownNameError, lookup
from relaysim.scenario.keys import ARRAYS, TABLES, TOP

# every scenario key with choices -> the registry the run looks its value up in
REGISTRY_OF_KEY = {
    "body.catalogue": BODIES,
    "body.gravity": GRAVITY_CHOICES,
    "traffic.drop_policy": DROP_POLICIES,
    "traffic.fidelity": FIDELITIES,
    "relay.scheduling": SCHEDULING_POLICIES,
    "ranging.schedule": SCHEDULES,
    "ranging.time_tag": TIME_TAGS,
    "ranging.fix_method": FIX_METHODS,
    "navigation.filter": FILTER_NAMES,
    "navigation.frame": NAV_FRAMES,
    "navigation.estimate": ESTIMABLE,
    "propagation.method": INTEGRATORS,
    "propagation.frame": FRAMES,
    "output.format": TABLE_FORMATS,
    "output.compare_gravity": COMPARE_GRAVITY,
}


def _keys_with_choices():
    out = {k: key for k, key in TOP.items() if key.choices}
    for t, spec in {**TABLES, **ARRAYS}.items():
        out.update({f"{t}.{k}": key for k, key in spec.items() if key.choices})
    return out


def test_every_choice_key_is_its_registry():
    keys = _keys_with_choices()
    assert set(keys) == set(REGISTRY_OF_KEY), "a key with choices must name its registry here"
    for path, key in keys.items():
        assert list(key.choices) == list(REGISTRY_OF_KEY[path]), path


def test_lookup_returns_the_value_and_names_every_valid_choice():
    reg = {"b": 2, "a": 1}
    assert lookup(reg, "a", "thing") == 1
    with pytest.raises(UnknownNameError) as err:
        lookup(reg, "c", "thing")
    assert str(err.value) == "unknown thing 'c'; valid: a, b"
    assert (err.value.what, err.value.name, err.value.valid) == ("thing", "c", ("a", "b"))
    assert isinstance(err.value, KeyError) and isinstance(err.value, ValueError)
    with pytest.raises(UnknownNameError, match=r"unknown thing \[1\]"):
        lookup(reg, [1], "thing")  # unhashable: unknown, not a TypeError


@pytest.mark.parametrize(
    "call, what",
    [
        (lambda: catalogue_body("pluto"), "body"),
        (lambda: gravity_model("mascon", catalogue_body("gaspra")), "gravity model"),
        (
            lambda: propagate(
                "x",
                catalogue_body("gaspra"),
                gravity_model("point", catalogue_body("gaspra")),
                [3e4, 0, 0, 0, 5, 0],
                10.0,
                PropagationSettings(method="rk4"),
            ),
            "integrator",
        ),  # fmt: skip
        (lambda: time_tag_offset_s("noon", [0.0], [0.0], [0.0]), "time tag"),
        (
            lambda: trilaterate([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 1, 1], method="magic"),
            "fix method",
        ),  # fmt: skip
        (lambda: RangingConfig(schedule="random"), "ranging.schedule"),
    ],
)
def test_every_public_lookup_raises_the_one_error(call, what):
    with pytest.raises(UnknownNameError) as err:
        call()
    assert err.value.what == what and err.value.valid


def test_ccsds_formats_use_the_same_lookup():
    from relaysim.output.ccsds import _format

    assert _format("kvn") is FORMATS["kvn"]
    with pytest.raises(UnknownNameError, match="valid: kvn, xml"):
        _format("json")
