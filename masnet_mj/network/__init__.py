"""The MAS-net as a network (docs/network.md): robots act on what reaches them.

Modules: :mod:`.knowledge` (what each robot holds of the others, the policy's view),
:mod:`.readings` (sensors to robots: loss, range, delay), :mod:`.messages` (robot to robot:
links in range, loss, delay), :mod:`.model` (one run's network, its counts). Plain numpy: no
MuJoCo, no Rerun.
"""

from masnet_mj.network.knowledge import Knowledge
from masnet_mj.network.model import NetworkModel, delay_ticks

__all__ = ["Knowledge", "NetworkModel", "delay_ticks"]
