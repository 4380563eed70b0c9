"""numpydoc docstrings (issue 10): every public function, class and method, and every package.

The public names of a module are its ``__all__``, else its names not starting with "_";
only functions and classes defined in that module are checked (a re-export is checked where
it is defined), and for a class also the public methods and properties in its own body.
Each is run through :func:`numpydoc.validate.validate`, and the test fails on the codes in
:data:`ENFORCED`, the ones that say a docstring is missing or does not match the signature.
Style codes (summary wording, capitals, full stops, examples, see-also) are not enforced.

To bring another package under the check, add it to :data:`PACKAGES`.
"""

import importlib
import inspect
import pkgutil
import sys
from pathlib import Path

import pytest
from numpydoc.validate import validate

import relaysim

#: Packages walked recursively with pkgutil; every module in them is checked.
PACKAGES = (
    "relaysim.runner",
    "relaysim.batch",
    "relaysim.experiments",
    "relaysim.scenario",
    "relaysim.bench",
    "relaysim.output",
    "relaysim.physics",
    "relaysim.estimation",
    "relaysim.network",
)
#: Single modules checked without walking (``relaysim`` itself would pull in every package).
MODULES = ("relaysim", "relaysim.cli")

#: numpydoc codes that fail the test.
ENFORCED = {
    "GL08": "no docstring",
    "GL06": "unknown section (e.g. 'Return' for 'Returns')",
    "GL07": "sections in the wrong order",
    "SS01": "no summary line",
    "PR01": "a parameter is not documented",
    "PR02": "a documented parameter does not exist",
    "PR04": "a parameter has no type",
    "RT01": "no Returns section for a function that returns something",
    "YD01": "no Yields section for a generator",
}

#: Packages whose ``__init__`` has no docstring yet, owned by other work; remove one when
#: its docstring is written (strict xfail: the test then fails until it is removed here).
PACKAGE_DOCSTRING_PENDING: set[str] = set()


def _modules():
    names = list(MODULES)
    for package in PACKAGES:
        names.append(package)
        path = importlib.import_module(package).__path__
        names += [m.name for m in pkgutil.walk_packages(path, package + ".")]
    return names


def _public_objects():
    found = []
    for module_name in _modules():
        module = importlib.import_module(module_name)
        names = getattr(module, "__all__", None)
        if names is None:
            names = [n for n in vars(module) if not n.startswith("_")]
        for name in names:
            obj = getattr(module, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if obj.__module__ != module_name:
                continue
            found.append(f"{module_name}.{name}")
            if inspect.isclass(obj):
                for attr, value in vars(obj).items():
                    if attr.startswith("_"):
                        continue
                    if isinstance(value, staticmethod | classmethod | property) or (
                        inspect.isfunction(value)
                    ):
                        found.append(f"{module_name}.{name}.{attr}")
    return found


OBJECTS = _public_objects()


def test_objects_found():
    # the walk itself works: a broken filter would pass every docstring test vacuously
    assert len(OBJECTS) > 150
    assert "relaysim.runner.run.run_scenario" in OBJECTS
    assert "relaysim.runner.result.RunResult.replace" in OBJECTS


#: Codes not checked for a typing.Protocol class: it is never constructed, so its
#: signature (``*args, **kwargs``) has no parameters to document; its fields go under
#: "Attributes".
PROTOCOL_EXEMPT = {"PR01", "PR02", "PR04"}


def _is_protocol(name):
    module_name, _, attr = name.rpartition(".")
    if module_name not in sys.modules:  # a method: Class.method
        return False
    obj = getattr(sys.modules[module_name], attr)
    return inspect.isclass(obj) and getattr(obj, "_is_protocol", False)


@pytest.mark.parametrize("name", OBJECTS)
def test_numpydoc(name):
    codes = set(ENFORCED) - (PROTOCOL_EXEMPT if _is_protocol(name) else set())
    errors = [f"{code} {msg}" for code, msg in validate(name)["errors"] if code in codes]
    assert not errors, f"{name}:\n  " + "\n  ".join(errors)


def _all_packages():
    root = Path(relaysim.__file__).parent
    names = ["relaysim"]
    for init in sorted(root.rglob("__init__.py")):
        parts = init.parent.relative_to(root.parent).parts
        names.append(".".join(parts))
    return sorted(set(names))


@pytest.mark.parametrize(
    "package",
    [
        pytest.param(
            p,
            marks=pytest.mark.xfail(strict=True, reason="docstring pending (other work)"),
        )
        if p in PACKAGE_DOCSTRING_PENDING
        else p
        for p in _all_packages()
    ],
)
def test_package_docstring(package):
    doc = importlib.import_module(package).__doc__
    assert doc and doc.strip(), f"{package}/__init__.py has no module docstring"
