"""Every public function and class of ``feasibility`` and ``controllers`` is documented.

What counts as public
    Every module of the two packages is imported (``pkgutil.walk_packages``).
    Its public names are those in ``__all__`` when the module defines it, else
    the names without a leading underscore whose objects are defined in that
    module (``obj.__module__`` is the module). Only functions and classes are
    checked; of a class, its public methods defined in the class body
    (functions, classmethods and staticmethods; properties take no
    parameters) are checked too.

What must be documented
    * a docstring (a dataclass's generated ``Name(field, ...)`` text does not
      count);
    * every parameter of the signature (``self``/``cls`` excluded; ``*args``
      and ``**kwargs`` may be written with or without their stars; private
      parameters, whose names start with an underscore, are exempt) in the
      numpydoc ``Parameters`` section, where ``a, b`` documents both;
    * for a class whose constructor is defined in the class itself (an
      ``__init__`` or ``__new__`` in its body, which includes every
      dataclass), every constructor parameter, in the ``Parameters`` or
      ``Attributes`` section of the class docstring or the ``Parameters``
      section of ``__init__``'s docstring. A subclass that inherits its
      constructor is documented by its base; a constructor that a library
      writes into the class (``typing.Protocol``'s placeholder) is not checked.

The one exclusion
    ``main`` functions of command-line modules whose only parameter is
    ``argv``: their options are documented by ``--help`` and the user guide.

The checker is itself tested on small synthetic objects below, so that it can
be seen to fail on an undocumented parameter.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import textwrap
import warnings
from types import ModuleType
from typing import Any, Callable, Iterator

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc, NumpyDocString

PACKAGES = ("feasibility", "controllers")


# ---------------------------------------------------------------------------
# The checker
# ---------------------------------------------------------------------------


def _names_in(doc: NumpyDocString, *sections: str) -> set[str]:
    """Parameter names documented in the given sections (``a, b`` gives both; stars dropped)."""
    names: set[str] = set()
    for section in sections:
        for item in doc[section]:
            for part in item.name.split(","):
                part = part.strip()
                if part:
                    names.add(part.lstrip("*").strip("\\").lstrip("*"))
    return names


def _parse(kind: type, obj: Any) -> NumpyDocString:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unknown sections are not this test's business
        return kind(obj) if kind is not NumpyDocString else NumpyDocString(obj)


def _signature_params(func: Callable[..., Any], drop_first: bool) -> list[str]:
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    params = list(sig.parameters.values())
    if drop_first and params:
        params = params[1:]
    return [p.name for p in params if not p.name.startswith("_")]


def _is_generated_dataclass_doc(cls: type, doc: str) -> bool:
    if not dataclasses.is_dataclass(cls):
        return False
    try:
        auto = cls.__name__ + str(inspect.signature(cls)).replace(" -> None", "")
    except (TypeError, ValueError):
        return False
    return doc.strip() == auto


def check_function(func: Callable[..., Any], qualname: str, drop_first: bool = False) -> list[str]:
    """Problems with the docstring of a function or method (empty list: none)."""
    doc = inspect.getdoc(func)
    if not doc or not doc.strip():
        return [f"{qualname}: no docstring"]
    params = _signature_params(func, drop_first)
    if not params:
        return []
    try:
        parsed = _parse(FunctionDoc, func)
    except Exception as exc:  # numpydoc raises ValueError and friends on malformed sections
        return [f"{qualname}: docstring cannot be parsed by numpydoc ({exc})"]
    documented = _names_in(parsed, "Parameters", "Other Parameters")
    missing = [p for p in params if p not in documented]
    return [f"{qualname}: parameter {p!r} not documented" for p in missing]


def _own_constructor(cls: type) -> Callable[..., Any] | None:
    for name in ("__init__", "__new__"):
        member = cls.__dict__.get(name)
        if member is not None:
            return member.__func__ if isinstance(member, (staticmethod, classmethod)) else member
    return None


def check_class(cls: type, qualname: str) -> list[str]:
    """Problems with a class's docstring, constructor parameters and public methods."""
    problems: list[str] = []
    raw = cls.__dict__.get("__doc__") or ""
    if not raw.strip() or _is_generated_dataclass_doc(cls, raw):
        problems.append(f"{qualname}: no docstring")
        raw = ""
    ctor = _own_constructor(cls)
    if ctor is not None and getattr(ctor, "__module__", None) != cls.__module__:
        ctor = None  # written by a library for the class (typing.Protocol's placeholder __init__)
    if ctor is not None:
        params = _signature_params(ctor, drop_first=True)
        if params:
            documented: set[str] = set()
            if raw:
                try:
                    documented |= _names_in(_parse(NumpyDocString, inspect.cleandoc(raw)), "Parameters",
                                            "Other Parameters", "Attributes")
                except Exception as exc:
                    problems.append(f"{qualname}: class docstring cannot be parsed by numpydoc ({exc})")
            init_doc = getattr(ctor, "__doc__", None)
            if init_doc and "__init__" in cls.__dict__:
                try:
                    documented |= _names_in(_parse(NumpyDocString, inspect.cleandoc(init_doc)), "Parameters",
                                            "Other Parameters")
                except Exception as exc:
                    problems.append(f"{qualname}.__init__: docstring cannot be parsed by numpydoc ({exc})")
            for p in params:
                if p not in documented:
                    problems.append(f"{qualname}: constructor parameter {p!r} not documented")
    for name, member in cls.__dict__.items():
        if name.startswith("_"):
            continue
        if isinstance(member, staticmethod):
            problems += check_function(member.__func__, f"{qualname}.{name}", drop_first=False)
        elif isinstance(member, classmethod):
            problems += check_function(member.__func__, f"{qualname}.{name}", drop_first=True)
        elif inspect.isfunction(member):
            problems += check_function(member, f"{qualname}.{name}", drop_first=True)
    return problems


def _is_cli_main(name: str, obj: Any) -> bool:
    return name == "main" and inspect.isfunction(obj) and _signature_params(obj, False) == ["argv"]


def public_objects(module: ModuleType) -> Iterator[tuple[str, Any]]:
    """``(name, object)`` for the public functions and classes of ``module``."""
    names = getattr(module, "__all__", None)
    if names is None:
        names = [
            n for n, obj in vars(module).items()
            if not n.startswith("_") and getattr(obj, "__module__", None) == module.__name__
        ]
    for name in names:
        obj = getattr(module, name, None)
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and not _is_cli_main(name, obj):
            yield name, obj


def check_object(name: str, obj: Any) -> list[str]:
    """Problems with one public function or class."""
    return check_class(obj, name) if inspect.isclass(obj) else check_function(obj, name)


def _module_names() -> list[str]:
    names: list[str] = []
    for package in PACKAGES:
        try:
            pkg = importlib.import_module(package)
        except Exception:  # reported by test_every_module_imports
            names.append(package)
            continue
        names.append(package)
        for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{package}."):
            names.append(info.name)
    return sorted(set(names))


def _collect() -> list[Any]:
    params = []
    seen: set[int] = set()
    for modname in _module_names():
        try:
            module = importlib.import_module(modname)
        except Exception:
            continue  # reported by test_every_module_imports
        for name, obj in public_objects(module):
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            qualname = f"{getattr(obj, '__module__', modname)}.{getattr(obj, '__qualname__', name)}"
            params.append(pytest.param(qualname, obj, id=qualname))
    return params


MODULES = _module_names()
OBJECTS = _collect()


# ---------------------------------------------------------------------------
# The checks on the packages
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("modname", MODULES)
def test_every_module_imports(modname: str) -> None:
    """Each module of the packages imports (otherwise its names cannot be checked)."""
    importlib.import_module(modname)


def test_packages_have_public_objects() -> None:
    """The walk finds the modules and names (guards against an empty parametrisation)."""
    assert any(m.startswith("feasibility.") for m in MODULES)
    assert len(OBJECTS) >= 10


@pytest.mark.parametrize("qualname,obj", OBJECTS)
def test_public_object_is_documented(qualname: str, obj: Any) -> None:
    """The object has a docstring and documents every parameter."""
    problems = check_object(qualname, obj)
    assert not problems, "\n".join(problems)


# ---------------------------------------------------------------------------
# The checker on synthetic objects: it must be able to fail
# ---------------------------------------------------------------------------


def _documented(a: float, b: int = 0, *args: Any, **kwargs: Any) -> float:
    """Add.

    Parameters
    ----------
    a, b
        Numbers.
    *args
        More numbers.
    **kwargs
        Ignored.
    """
    return a + b


def _undocumented_param(a: float, forgotten: int = 0) -> float:
    """Add.

    Parameters
    ----------
    a
        A number.
    """
    return a + forgotten


def _no_parameters_section(a: float) -> float:
    """Return ``a``."""
    return a


def _no_docstring(a: float) -> float:
    return a


@dataclasses.dataclass(frozen=True)
class _DocumentedSpec:
    """A spec.

    Parameters
    ----------
    x
        A value [m].

    Attributes
    ----------
    y
        Another value [s].
    """

    x: float
    y: float = 1.0

    def scaled(self, factor: float) -> float:
        """``x`` times ``factor``.

        Parameters
        ----------
        factor
            Scale.
        """
        return self.x * factor


@dataclasses.dataclass(frozen=True)
class _SpecWithUndocumentedField:
    """A spec.

    Parameters
    ----------
    x
        A value [m].
    """

    x: float
    y: float = 1.0


@dataclasses.dataclass(frozen=True)
class _SpecWithoutDocstring:
    x: float


class _ClassWithUndocumentedMethod:
    """A class.

    Parameters
    ----------
    a
        A value.
    """

    def __init__(self, a: float) -> None:
        self.a = a

    def shift(self, by: float) -> float:
        """Shift ``a``."""
        return self.a + by


class _Subclass(ValueError):
    """Inherits its constructor from ``ValueError``: no constructor parameters to document here."""


def test_checker_accepts_documented_function() -> None:
    """Grouped names ``a, b`` and starred ``*args``/``**kwargs`` count as documented."""
    assert check_function(_documented, "f") == []


def test_checker_fails_on_undocumented_parameter() -> None:
    """A parameter missing from the Parameters section is reported by name."""
    assert check_function(_undocumented_param, "f") == ["f: parameter 'forgotten' not documented"]


def test_checker_fails_without_parameters_section() -> None:
    """A one-line docstring does not document the parameters of a function that has some."""
    assert check_function(_no_parameters_section, "f") == ["f: parameter 'a' not documented"]


def test_checker_fails_without_docstring() -> None:
    """A function without a docstring is reported."""
    assert check_function(_no_docstring, "f") == ["f: no docstring"]


def test_checker_accepts_dataclass_fields_in_parameters_or_attributes() -> None:
    """Dataclass fields may be documented under Parameters or Attributes; methods are checked too."""
    assert check_class(_DocumentedSpec, "C") == []


def test_checker_fails_on_undocumented_dataclass_field() -> None:
    """An undocumented field of a dataclass (a constructor parameter) is reported."""
    assert check_class(_SpecWithUndocumentedField, "C") == ["C: constructor parameter 'y' not documented"]


def test_checker_treats_generated_dataclass_doc_as_missing() -> None:
    """``dataclass`` writes ``Name(x: float)`` as the docstring; that is not documentation."""
    problems = check_class(_SpecWithoutDocstring, "C")
    assert problems[0] == "C: no docstring"
    assert "C: constructor parameter 'x' not documented" in problems


def test_checker_fails_on_undocumented_method_parameter() -> None:
    """Public methods must document their parameters like functions."""
    assert check_class(_ClassWithUndocumentedMethod, "C") == ["C.shift: parameter 'by' not documented"]


def test_checker_skips_inherited_constructor() -> None:
    """A class without its own constructor has no constructor parameters to document."""
    assert check_class(_Subclass, "C") == []


def test_checker_skips_protocol_placeholder_constructor() -> None:
    """``typing.Protocol`` puts a generic ``__init__(*args, **kwargs)`` into the class: not the author's to document."""
    from typing import Protocol

    class _Proto(Protocol):
        """A structural type."""

        def f(self) -> int:
            """A method without parameters."""

    assert check_class(_Proto, "P") == []


def test_cli_main_with_only_argv_is_excluded() -> None:
    """``main(argv)`` of a CLI module is the one documented exclusion; other mains are checked."""
    module = ModuleType("fake_cli")
    exec(
        textwrap.dedent(
            '''
            __all__ = ["main", "helper"]
            def main(argv=None):
                """Entry point."""
            def helper(x):
                """Help."""
            '''
        ),
        module.__dict__,
    )
    assert [name for name, _ in public_objects(module)] == ["helper"]
    assert check_object("helper", module.helper) == ["helper: parameter 'x' not documented"]
