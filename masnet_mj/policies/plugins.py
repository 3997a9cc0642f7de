"""Policies from outside the package: ``"package.module:ClassName"`` and installed plug-ins.

Besides a registered name, ``policy.algorithm`` may be

- ``"package.module:ClassName"``: the module is imported (from ``sys.path``; the command line
  adds the current directory, :func:`masnet_mj.cli.common.search_working_directory`) and its
  :class:`~masnet_mj.policies.Policy` subclass registered under that exact string, so that a
  run's resolved ``scenario.toml`` names it again;
- a name that an installed distribution declares in the entry-point group
  ``masnet_mj.policies`` (``[project.entry-points."masnet_mj.policies"]``,
  ``halfway = "pkg.mod:Halfway"``), registered under that name.

:func:`load_policy` is the scenario layer's loader
(:func:`~masnet_mj.scenario.algorithms.install_loader`): the scenario calls it for a name not
registered, so a scenario of a built-in policy imports nothing and reads no package metadata.
Importing a module runs its code: a scenario that names one is as trusted as the module.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect

from masnet_mj.exceptions import PolicyError
from masnet_mj.policies.base import Policy
from masnet_mj.policies.registry import register_policy
from masnet_mj.scenario.algorithms import unknown_algorithm

#: The entry-point group through which installed distributions add policies.
ENTRY_POINT_GROUP = "masnet_mj.policies"
#: Longest text of a user's value or of an exception kept in a message [characters].
MAX_SHOWN = 120


def load_policy(name: str) -> None:
    """Register ``name``: a ``"package.module:ClassName"``, or an installed plug-in's name.

    Raises:
        PolicyError: One line: ``unknown value 'x'. Available: ...`` (the registered names,
            then the plug-ins'), or why the module, the class or the entry point does not load.
    """
    if ":" in name:
        register_policy(name, import_policy(name))
        return
    found = [entry for entry in _entry_points() if entry.name == name]
    if not found:
        raise unknown_algorithm(name, (entry.name for entry in _entry_points()))
    entry = found[0]  # two distributions declaring one name: the first on sys.path wins
    try:
        # Without its extras and spaces ("pkg.mod : Class [extra]"): the object it names.
        policy = import_policy("".join(entry.value.partition("[")[0].split()))
    except PolicyError as exc:
        raise PolicyError(f"entry point {_described(entry)}: {exc}") from None
    register_policy(name, policy)


def import_policy(path: str) -> type[Policy]:
    """The :class:`Policy` subclass that ``"package.module:ClassName"`` names, imported.

    Raises:
        PolicyError: The text is not of that form, the module does not import, it has no such
            attribute, or the attribute is not a concrete ``Policy`` subclass.
    """
    module, _, attr = path.partition(":")
    if not (_dotted_name(module) and _dotted_name(attr)):
        raise PolicyError(f"{_shown(path)} is not of the form 'package.module:ClassName'")
    return _import_class(module, attr)


def _import_class(module_name: str, attr: str) -> type[Policy]:
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # ImportError, or whatever the module's own code raised
        raise PolicyError(f"cannot import module {module_name!r} ({_exception(exc)})") from None
    found: object = module
    for part in attr.split("."):
        try:
            found = getattr(found, part)
        except AttributeError:
            raise PolicyError(
                f"module {module_name!r} has no attribute {attr!r}{_policies_in(module)}"
            ) from None
    path = f"{module_name}:{attr}"
    if not (isinstance(found, type) and issubclass(found, Policy)):
        raise PolicyError(f"{path!r} is {_kind(found)}, not a Policy subclass")
    if inspect.isabstract(found):
        missing = ", ".join(sorted(found.__abstractmethods__))
        raise PolicyError(f"{path!r} is abstract (it does not implement {missing})")
    return found


def _entry_points() -> importlib.metadata.EntryPoints:
    # Read through the module attribute, so that a test can stand in for the metadata.
    return importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)


def _described(entry: importlib.metadata.EntryPoint) -> str:
    """``'halfway = pkg.mod:Halfway' (pkg 1.0)``: the line of ``entry_points.txt`` and who
    wrote it."""
    dist = getattr(entry, "dist", None)
    owner = f" ({dist.metadata['Name']} {dist.version})" if dist is not None else ""
    return f"'{entry.name} = {entry.value}'{owner}"


def _dotted_name(text: str) -> bool:
    return all(part.isidentifier() for part in text.split("."))


def _policies_in(module: object) -> str:
    """``. Available: A, B``: the module's concrete policies (its own or imported), if any."""
    names = [
        name
        for name, value in vars(module).items()
        if isinstance(value, type) and issubclass(value, Policy) and not inspect.isabstract(value)
    ]
    return f". Available: {', '.join(names)}" if names else " (it has no Policy subclass)"


def _kind(value: object) -> str:
    """``a class``, ``a function``, ``an int``: what was found in place of a policy."""
    name = "class" if isinstance(value, type) else type(value).__name__
    return f"{'an' if name[0] in 'aeiou' else 'a'} {name}"


def _exception(exc: Exception) -> str:
    """``ModuleNotFoundError: No module named 'x'``: the first line, cut short."""
    lines = str(exc).strip().splitlines()
    text = f"{type(exc).__name__}: {lines[0]}" if lines else type(exc).__name__
    return text if len(text) <= MAX_SHOWN else f"{text[: MAX_SHOWN - 3]}..."


def _shown(text: str) -> str:
    """``repr(text)``, cut short: a hostile value must not make a long message."""
    if len(text) <= MAX_SHOWN // 3:
        return repr(text)
    return f"{text[: MAX_SHOWN // 3]!r}... ({len(text)} characters)"
