"""Writing what runs produce: path checks, strict atomic files, a run's folder."""

from masnet_mj.output.files import csv_cell, json_text, strict, write_atomic
from masnet_mj.output.paths import (
    RUN_FILES,
    check_distinct,
    distinct_folders,
    inside,
    probe_file,
    probe_folder,
)
from masnet_mj.output.provenance import provenance
from masnet_mj.output.run_folder import RunFolder, csv_header, write_metrics, write_run

__all__ = [
    "RUN_FILES",
    "RunFolder",
    "check_distinct",
    "csv_cell",
    "csv_header",
    "distinct_folders",
    "inside",
    "json_text",
    "probe_file",
    "probe_folder",
    "provenance",
    "strict",
    "write_atomic",
    "write_metrics",
    "write_run",
]
