"""Reference shaping between the policy's targets and the PD law.

A :class:`ReferenceFilter` turns the targets of a tick into the reference the PD law tracks.
``safety.mode = "none"`` is :class:`PassThrough`: the reference is the target itself, at rest.
``safety.mode = "mink"`` is :class:`MinkSafety`: a differential-IK step with mink that keeps the
references collision-free, inside the arena and speed-limited.

Modules: :mod:`~masnet_mj.safety.base` (the reference, the base, the two solver-free
references), :mod:`~masnet_mj.safety.tuning` (the gains, derived from the PD law),
:mod:`~masnet_mj.safety.rows` (the collision row, written once),
:mod:`~masnet_mj.safety.solver` (the one interface of the solvers and the one choice among
them), :mod:`~masnet_mj.safety.mink_layer` (the mink layer, which builds them),
:mod:`~masnet_mj.safety.whole_scene` (mink's whole-scene QP, the reference, and the closed form
before it, :mod:`~masnet_mj.safety.closed_form`), :mod:`~masnet_mj.safety.grouped` (one QP per
group of interacting robots, with :mod:`~masnet_mj.safety.groups` and
:mod:`~masnet_mj.safety.group_qp`) and :mod:`~masnet_mj.safety.split` (the split coupling:
each robot's own QP, all solved at once, with :mod:`~masnet_mj.safety.planar_qp`). The package
is the only part of masnet-mj that imports mink. The why and the measured figures are in
docs/safety.md and docs/swarm.md.
"""

from masnet_mj.safety.base import PassThrough, Reference, ReferenceFilter, hold
from masnet_mj.safety.closed_form import DAMPING, SeparableStep
from masnet_mj.safety.ik_problem import SOLVER
from masnet_mj.safety.mink_layer import MinkSafety
from masnet_mj.safety.solver import SafetyProblem, SafetySolver, Solution, choose
from masnet_mj.safety.tuning import Tuning, derive_tuning

__all__ = [
    "DAMPING",
    "SOLVER",
    "MinkSafety",
    "PassThrough",
    "Reference",
    "ReferenceFilter",
    "SafetyProblem",
    "SafetySolver",
    "SeparableStep",
    "Solution",
    "Tuning",
    "choose",
    "derive_tuning",
    "hold",
]
