"""The folder a run takes: the one asked for, unless it holds an earlier different run.

The one rule of ``run`` and ``compare`` (and, for its runs' folders, of ``sweep``: see
:mod:`masnet_mj.experiments.sweep`): the folder asked for is taken if it holds no run or the
same run (:mod:`~masnet_mj.output.earlier`), which the new run replaces; an earlier
*different* run there is kept, and the new run goes to the first of ``NAME-2``, ``NAME-3``,
... that holds no run or the same run. ``replace`` (``--replace``) takes the folder asked for
whatever it holds. Each candidate is judged under its lock, after a dead writer's commit is
finished (:meth:`~masnet_mj.output.transaction.Transaction.open`), so what is judged is what
the folder holds until this run commits.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from masnet_mj.exceptions import OutputError
from masnet_mj.output.earlier import EarlierRun, earlier_run
from masnet_mj.output.run_folder import RunFolder
from masnet_mj.scenario.config import Scenario

#: The most folders ``NAME-2``, ``NAME-3``, ... tried before giving up.
MAX_CANDIDATES = 1000


def candidates(folder: Path) -> Iterator[Path]:
    """``folder``, then ``folder-2``, ``folder-3``, ... (at most :data:`MAX_CANDIDATES`)."""
    yield folder
    for n in range(2, MAX_CANDIDATES + 1):
        yield folder.with_name(f"{folder.name}-{n}")


@dataclass
class Claim:
    """The folder a run took, locked.

    Attributes:
        folder: The run's folder, its lock held.
        earlier: The run it holds (the same run; with ``replace``, any run), or None.
        kept: The folders passed over, each with the earlier different run it keeps.
    """

    folder: RunFolder
    earlier: EarlierRun | None = None
    kept: list[tuple[Path, EarlierRun]] = field(default_factory=list)

    def kept_line(self) -> str | None:
        """One line naming the earlier run kept in the folder asked for, or None."""
        if not self.kept:
            return None
        first, run = self.kept[0]
        return (
            f"kept the earlier run in {first}, {run.describe()}; this run is in "
            f"{self.folder.path} (--replace replaces it)"
        )


def claim_folder(
    folder: Path,
    scenario: Scenario,
    provenance: dict[str, Any] | None = None,
    *,
    replace: bool = False,
    flag: str = "--out",
    taken: Sequence[Path] = (),
) -> Claim:
    """Lock the folder a run of ``scenario`` writes (see the module's docstring).

    Args:
        folder: The folder asked for.
        scenario: The run's resolved scenario.
        provenance: The ``provenance`` entry of the run's ``summary.json``.
        replace: Take ``folder`` whatever run it holds (``--replace``).
        flag: The option that named it, for messages.
        taken: Folders this command took for its other runs (``compare``): passed over.

    Raises:
        FolderBusy: Another process is writing a candidate.
        OutputError: A candidate cannot be written, or every one holds another run.
    """
    kept: list[tuple[Path, EarlierRun]] = []
    claimed = {path.resolve() for path in taken}
    for candidate in candidates(folder):
        if candidate.resolve() in claimed or (candidate.exists() and not candidate.is_dir()):
            continue
        run_folder = RunFolder(candidate, provenance, flag)
        run_folder.open()
        try:
            earlier = earlier_run(candidate, scenario)
        except BaseException:  # a stop signal while it reads: no staging folder left
            run_folder.release()
            raise
        if earlier is None or earlier.same or replace:
            return Claim(run_folder, earlier, kept)
        run_folder.release()
        kept.append((candidate, earlier))
    raise OutputError(
        f"{flag} {folder}: it and {folder.name}-2 to {folder.name}-{MAX_CANDIDATES} all hold "
        "other runs; give another --out, or --replace"
    )
