"""masnet-mj: a multi-actuator-sensor network simulated in MuJoCo.

Robots track leaking pollution sources with the discrete CVT of Algorithm 1 and share the
workload with the consensus of Algorithm 2, guided by a field of static sensors.
"""

from typing import TYPE_CHECKING

# The policies register their names (and traits) with the scenario layer, which imports no
# policy: import them here, so that every scenario, from a file or from Python, knows the
# built-in ones.
import masnet_mj.policies  # noqa: F401
from masnet_mj.exceptions import MasnetError, OutputError, ScenarioError
from masnet_mj.result import RunResult
from masnet_mj.scenario import Scenario, load_scenario

if TYPE_CHECKING:  # imported lazily at run time, see __getattr__
    from masnet_mj.api import run, sweep

__version__ = "0.1.0"

__all__ = [
    "MasnetError",
    "OutputError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "load_scenario",
    "run",
    "sweep",
]


def __getattr__(name: str) -> object:
    # Simulation pulls in MuJoCo; import it only when asked, so that loading a scenario (and
    # the plain-numpy algorithms) stays light.
    if name == "Simulation":
        from masnet_mj.simulation import Simulation

        return Simulation
    if name in ("run", "sweep"):
        # The API imports the experiments (and, when it runs, MuJoCo): only when asked.
        from masnet_mj import api

        return getattr(api, name)
    raise AttributeError(f"module 'masnet_mj' has no attribute {name!r}")
