"""How a run ends: complete, interrupted by a stop signal, or diverged (and why)."""

from __future__ import annotations

from masnet_mj.health import divergence
from masnet_mj.stopping import StopRequest
from masnet_mj.tick import RunInfo, TickState


class RunEnd:
    """How a run ended: its status, the stop signal, or the reason it diverged."""

    def __init__(self) -> None:
        self.status = "complete"
        self.signum: int | None = None
        self.reason: str | None = None
        self.messages: list[str] = []

    def check(self, state: TickState, stop: StopRequest | None, info: RunInfo) -> bool:
        """Whether the run stops after ``state`` (observed; its decision not acted on).

        Args:
            state: The tick just observed.
            stop: The stop signals' request (:meth:`Simulation.run`), or None where nobody
                listens for them (a run driven by ``step()``).
            info: The run's static description.
        """
        reason = divergence(state, info.arena_size, info.hull_radius)
        if reason is not None:
            self.status, self.reason = "diverged", reason
            return True
        if stop is not None and stop.requested:
            # Stop between ticks: the last row, the observers' last frame and the final
            # positions all describe the same state.
            self.status, self.signum = "interrupted", stop.signum
            return True
        return False
