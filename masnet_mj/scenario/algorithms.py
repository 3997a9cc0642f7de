"""The names ``policy.algorithm`` may take, and what the scenario's checks read about each.

The policies sit above the scenario (each is built from one), so the scenario cannot ask a
policy class about itself without an import cycle. It keeps this table instead, and
:func:`masnet_mj.policies.register_policy` fills it in as it registers each class, from the
class's own :attr:`~masnet_mj.policies.Policy.uses_graph`,
:attr:`~masnet_mj.policies.Policy.needs_plumes` and
:attr:`~masnet_mj.policies.Policy.reads_network`. The package's ``__init__`` imports the
policies, so the built-in names are here before any scenario is built.

A name nothing registered yet (``"package.module:ClassName"``, an installed plug-in's name) is
the business of the *loader* the policies install (:func:`install_loader`): the scenario asks it
to register the name, through :func:`resolve_algorithm`, and never learns how. Without a loader,
only registered names are valid.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import NamedTuple

from masnet_mj.exceptions import PolicyError


class AlgorithmTraits(NamedTuple):
    """What the cross-key checks (:mod:`~masnet_mj.scenario.checks`) need to know of a policy.

    Attributes:
        uses_graph: It uses the eternal communication graph (``policy.graph``,
            ``policy.ba_edges``); the scenario checks those keys only then.
        needs_plumes: It integrates the analytic plumes of the sources itself, so it cannot
            follow an evolving gas; the scenario asks for ``gas.model = "analytic"``.
        reads: The ``policy`` keys it reads besides ``algorithm`` (``"encroach_gain"``, ...);
            None: every one. A sweep's baseline runs once for all values of the others.
        reads_network: It decides from what reached each robot (the believed partition and
            :class:`~masnet_mj.network.Knowledge`), so a ``[network]`` other than the perfect
            one may run it; the scenario rejects that pairing otherwise.
    """

    uses_graph: bool = False
    needs_plumes: bool = False
    reads: frozenset[str] | None = None
    reads_network: bool = False


#: Registers a name nothing registered yet (with :func:`register_algorithm`), or raises
#: :class:`~masnet_mj.exceptions.PolicyError` saying, in one line, why it cannot.
AlgorithmLoader = Callable[[str], None]

_ALGORITHMS: dict[str, AlgorithmTraits] = {}
_LOADER: list[AlgorithmLoader] = []


def register_algorithm(name: str, traits: AlgorithmTraits) -> None:
    """Make ``policy.algorithm = name`` valid, with ``traits``.

    Called by :func:`~masnet_mj.policies.register_policy`, which refuses a name taken by
    another class first; a second call for the same name replaces its traits.
    """
    _ALGORITHMS[name] = traits


def algorithm_names() -> tuple[str, ...]:
    """The registered names, in registration order."""
    return tuple(_ALGORITHMS)


def algorithm_traits(name: str) -> AlgorithmTraits:
    """The traits of the registered name ``name`` (checked by the field's own value check).

    Raises:
        KeyError: If ``name`` is not registered.
    """
    return _ALGORITHMS[name]


def install_loader(loader: AlgorithmLoader) -> None:
    """Make ``loader`` the one :func:`resolve_algorithm` asks about names not registered.

    Called by :mod:`masnet_mj.policies` on import (:func:`masnet_mj.policies.plugins.load_policy`);
    a second call replaces the first loader.
    """
    _LOADER[:] = [loader]


def resolve_algorithm(name: str) -> AlgorithmTraits:
    """The traits of ``name``, registered first by the installed loader if it is not yet.

    This is the check of ``policy.algorithm`` (:mod:`~masnet_mj.scenario.values`): a
    registered name costs one dict look-up; only another name reaches the loader, which may
    import a module.

    Raises:
        PolicyError: The name is unknown (``unknown value 'x'. Available: ...``), or the
            loader cannot load it (its reason).
    """
    if name not in _ALGORITHMS and _LOADER:
        _LOADER[0](name)
    try:
        return _ALGORITHMS[name]
    except KeyError:
        raise unknown_algorithm(name) from None


def unknown_algorithm(name: str, more: Iterable[str] = ()) -> PolicyError:
    """The error for an unknown name: ``unknown value 'x'. Available: cvt, consensus, ...``.

    Args:
        name: The name asked for.
        more: Names a loader could load besides the registered ones (installed plug-ins);
            listed after them.
    """
    names = dict.fromkeys([*_ALGORITHMS, *more])
    return PolicyError(f"unknown value {name!r}. Available: {', '.join(names)}")
