"""Policies: how each robot chooses its target per tick. One module per policy.

To add one, write a :class:`Policy` subclass in its own module and register it below. From
outside the package, call :func:`register_policy` before the scenario is built, name the class
itself (``policy.algorithm = "package.module:ClassName"``), or declare it in an installed
distribution's entry points (group ``masnet_mj.policies``): :mod:`.plugins`.
"""

from masnet_mj.policies.base import NO_LINKS, Decision, Observation, Policy
from masnet_mj.policies.consensus import ConsensusPolicy
from masnet_mj.policies.cvt import CvtPolicy
from masnet_mj.policies.cvt_exact import ExactCvtPolicy
from masnet_mj.policies.plugins import ENTRY_POINT_GROUP, import_policy, load_policy
from masnet_mj.policies.power_equitable import PowerEquitablePolicy
from masnet_mj.policies.registry import make_policy, policy_class, policy_names, register_policy
from masnet_mj.policies.targets import MODE_CVT, MODE_ENCROACH, Targets, cvt_targets, plain_targets
from masnet_mj.scenario.algorithms import install_loader

register_policy("cvt", CvtPolicy)
register_policy("consensus", ConsensusPolicy)
register_policy("cvt-exact", ExactCvtPolicy)
register_policy("power-equitable", PowerEquitablePolicy)
# Any other name ("package.module:ClassName", a plug-in's) is loaded when a scenario names it.
install_loader(load_policy)

__all__ = [
    "ENTRY_POINT_GROUP",
    "MODE_CVT",
    "MODE_ENCROACH",
    "NO_LINKS",
    "ConsensusPolicy",
    "CvtPolicy",
    "Decision",
    "ExactCvtPolicy",
    "Observation",
    "Policy",
    "PowerEquitablePolicy",
    "Targets",
    "cvt_targets",
    "import_policy",
    "make_policy",
    "plain_targets",
    "policy_class",
    "policy_names",
    "register_policy",
]
