"""Policies: how each robot chooses its target per tick. One module per policy.

To add one, write a :class:`Policy` subclass in its own module and register it below (or, from
outside the package, call :func:`register_policy` before the scenario is built).
"""

from masnet_mj.policies.base import NO_LINKS, Decision, Observation, Policy
from masnet_mj.policies.consensus import ConsensusPolicy
from masnet_mj.policies.cvt import CvtPolicy
from masnet_mj.policies.cvt_exact import ExactCvtPolicy
from masnet_mj.policies.power_equitable import PowerEquitablePolicy
from masnet_mj.policies.registry import make_policy, policy_class, policy_names, register_policy
from masnet_mj.policies.targets import MODE_CVT, MODE_ENCROACH, Targets, cvt_targets

register_policy("cvt", CvtPolicy)
register_policy("consensus", ConsensusPolicy)
register_policy("cvt-exact", ExactCvtPolicy)
register_policy("power-equitable", PowerEquitablePolicy)

__all__ = [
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
    "make_policy",
    "policy_class",
    "policy_names",
    "register_policy",
]
