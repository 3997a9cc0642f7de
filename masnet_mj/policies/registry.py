"""The policy registry: ``policy.algorithm`` names to :class:`Policy` classes.

Registering a class also tells the scenario layer the name and the class's traits
(:mod:`masnet_mj.scenario.algorithms`), so that a scenario naming it validates, and its
cross-key checks (the graph keys, the gas model) follow the class, without the scenario
importing any policy. A name not registered (``"package.module:ClassName"``, an installed
plug-in's) is registered on first use by :mod:`masnet_mj.policies.plugins`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from masnet_mj.exceptions import PolicyError
from masnet_mj.scenario.algorithms import (
    AlgorithmTraits,
    register_algorithm,
    resolve_algorithm,
    unknown_algorithm,
)

if TYPE_CHECKING:
    from masnet_mj.policies.base import Policy
    from masnet_mj.scenario import Scenario

_POLICIES: dict[str, type[Policy]] = {}


def register_policy(name: str, policy: type[Policy]) -> None:
    """Make ``policy.algorithm = name`` choose ``policy``.

    Raises:
        PolicyError: If the name is already taken by another class.
    """
    known = _POLICIES.get(name)
    if known is not None and known is not policy:
        raise PolicyError(f"policy {name!r} is already registered ({known.__qualname__})")
    _POLICIES[name] = policy
    register_algorithm(
        name,
        AlgorithmTraits(policy.uses_graph, policy.needs_plumes, policy.reads, policy.reads_network),
    )


def policy_names() -> tuple[str, ...]:
    """The registered names, in registration order."""
    return tuple(_POLICIES)


def policy_class(name: str) -> type[Policy]:
    """The class registered under ``name``, registering a ``"package.module:ClassName"`` or an
    installed plug-in's name first (:func:`~masnet_mj.policies.plugins.load_policy`).

    Raises:
        PolicyError: ``unknown value 'name'. Available: cvt, consensus, ...``, or why the
            class does not load.
    """
    if name not in _POLICIES:
        resolve_algorithm(name)
    try:
        return _POLICIES[name]
    except KeyError:  # a name given traits without a class (register_algorithm alone)
        raise unknown_algorithm(name) from None


def make_policy(scenario: Scenario) -> Policy:
    """The scenario's policy (``policy.algorithm``), built from the scenario."""
    return policy_class(scenario.policy.algorithm)(scenario)
