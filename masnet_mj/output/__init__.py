"""Writing what runs produce: path checks, strict atomic files, a run's folder."""

from masnet_mj.output.claim import Claim, claim_folder
from masnet_mj.output.earlier import EarlierRun, earlier_run
from masnet_mj.output.files import (
    DISK_ERRORS,
    csv_cell,
    json_text,
    strict,
    write_atomic,
    write_error,
    writing,
)
from masnet_mj.output.paths import (
    RUN_FILES,
    check_distinct,
    disk_full,
    inside,
    probe_file,
    probe_folder,
    same_file,
)
from masnet_mj.output.provenance import provenance
from masnet_mj.output.run_folder import (
    RunFolder,
    check_rerun,
    csv_header,
    ran,
    write_metrics,
    write_run,
)
from masnet_mj.output.transaction import STAGING, FolderBusy, Transaction

__all__ = [
    "DISK_ERRORS",
    "RUN_FILES",
    "STAGING",
    "Claim",
    "EarlierRun",
    "FolderBusy",
    "RunFolder",
    "Transaction",
    "check_distinct",
    "check_rerun",
    "claim_folder",
    "csv_cell",
    "csv_header",
    "disk_full",
    "earlier_run",
    "inside",
    "json_text",
    "probe_file",
    "probe_folder",
    "provenance",
    "ran",
    "same_file",
    "strict",
    "write_atomic",
    "write_error",
    "write_metrics",
    "write_run",
    "writing",
]
