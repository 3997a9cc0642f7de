"""The names ``policy.algorithm`` may take, and what the scenario's checks read about each.

The policies sit above the scenario (each is built from one), so the scenario cannot ask a
policy class about itself without an import cycle. It keeps this table instead, and
:func:`masnet_mj.policies.register_policy` fills it in as it registers each class, from the
class's own :attr:`~masnet_mj.policies.Policy.uses_graph` and
:attr:`~masnet_mj.policies.Policy.needs_plumes`. The package's ``__init__`` imports the
policies, so the built-in names are here before any scenario is built.
"""

from __future__ import annotations

from typing import NamedTuple


class AlgorithmTraits(NamedTuple):
    """What the cross-key checks (:mod:`~masnet_mj.scenario.checks`) need to know of a policy.

    Attributes:
        uses_graph: It uses the eternal communication graph (``policy.graph``,
            ``policy.ba_edges``); the scenario checks those keys only then.
        needs_plumes: It integrates the analytic plumes of the sources itself, so it cannot
            follow an evolving gas; the scenario asks for ``gas.model = "analytic"``.
    """

    uses_graph: bool = False
    needs_plumes: bool = False


_ALGORITHMS: dict[str, AlgorithmTraits] = {}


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
