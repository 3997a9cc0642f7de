"""The paper's study over seeds and its report: ``masnet-mj reproduce``."""

from masnet_mj.reproduce.claims import CLAIMS, Claim, judge, verdict
from masnet_mj.reproduce.report import write_report
from masnet_mj.reproduce.study import VARIANTS, Task, paper_tasks, run_study, run_task

__all__ = [
    "CLAIMS",
    "VARIANTS",
    "Claim",
    "Task",
    "judge",
    "paper_tasks",
    "run_study",
    "run_task",
    "verdict",
    "write_report",
]
