import csv
import json
import subprocess
import sys

import pytest

from masnet_mj.cli import main


def _run(args, capsys):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_run_writes_summary_and_metrics(tmp_path, scenario_dir, capsys):
    out = tmp_path / "out"
    code, stdout, _ = _run(
        ["run", scenario_dir / "paper-dynamic-consensus.toml", "--out", out, "--duration", "2"],
        capsys,
    )
    assert code == 0
    assert "paper-dynamic-consensus: ran 2.00 s simulated" in stdout
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "scenario",
        "seed",
        "algorithm",
        "n_robots",
        "n_sensors",
        "sim_time_s",
        "wall_time_s",
        "h1_final",
        "h2_final",
        "h1_tail_mean",
        "h2_tail_mean",
        "mean_centroid_distance_final",
        "workloads_final",
        "positions_final",
        "sources_final",
    ):
        assert key in summary
    assert summary["algorithm"] == "consensus" and summary["n_sensors"] == 10000
    assert summary["sim_time_s"] == 2.0
    assert len(summary["positions_final"]) == 12 and len(summary["sources_final"]) == 4
    for name in ("summary.json", "metrics.csv"):
        assert (
            out / name
        ).stat().st_mode & 0o044 == 0o044  # readable by others, like a plain write
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert len(rows) == 101  # one per 50 Hz tick plus the final state
    assert list(rows[0])[:5] == ["t", "h1", "h2", "mean_centroid_distance", "workload_00"]
    assert "workload_11" in rows[0]
    assert list(rows[0])[-3:] == ["min_pair_distance", "robot_contacts", "encroaching"]
    assert any(int(r["encroaching"]) > 0 for r in rows)  # Algorithm 2 does encroach
    assert all(0 <= int(r["encroaching"]) <= 12 for r in rows)
    assert int(rows[-1]["robot_contacts"]) == summary["robot_contacts"]
    assert float(rows[-1]["h2"]) == summary["h2_final"]
    assert sum(float(rows[-1][f"workload_{i:02d}"]) for i in range(12)) == pytest.approx(
        sum(summary["workloads_final"])
    )
    # evasive sources moved away from where they started
    assert summary["sources_final"] != [[0.3, 0.3], [0.3, 0.7], [0.7, 0.3], [0.7, 0.7]]


def test_same_seed_same_summary(tmp_path, scenario_dir, capsys):
    docs = []
    for k, seed in enumerate([3, 3, 4]):
        out = tmp_path / f"run{k}"
        args = ["run", scenario_dir / "paper-dynamic-consensus.toml", "--out", out]
        assert _run([*args, "--duration", "3", "--seed", seed], capsys)[0] == 0
        doc = json.loads((out / "summary.json").read_text())
        for wall_clock in ("wall_time_s", "safety_solve_ms_mean"):
            doc.pop(wall_clock)
        docs.append(doc)
    assert docs[0] == docs[1]
    assert docs[0]["positions_final"] != docs[2]["positions_final"]


def test_compare_prints_both_runs(scenario_dir, capsys):
    code, stdout, _ = _run(
        [
            "compare",
            scenario_dir / "paper-static-cvt.toml",
            scenario_dir / "paper-static-consensus.toml",
            "--duration",
            "1",
        ],
        capsys,
    )
    assert code == 0
    lines = stdout.splitlines()
    assert lines[0] == "seed 0"
    assert lines[3].startswith("paper-static-cvt ") and " cvt " in lines[3]
    assert lines[4].startswith("paper-static-consensus ") and " consensus " in lines[4]
    assert lines[5].startswith("H2 tail ratio paper-static-consensus / paper-static-cvt: ")


BAD = [
    ("missing.toml", None, "missing.toml: file not found"),
    ("bad.toml", "seed = = 1", "bad.toml: malformed TOML: "),
    ("bad.toml", "[robots]\nspeed = 1", "bad.toml: robots.speed: unknown key"),
    (
        "bad.toml",
        "[robots]\ncount = '12'",
        "bad.toml: robots.count: must be an integer, got a string",
    ),
    ("bad.toml", "[robots]\ncount = -2", "bad.toml: robots.count: must be positive, got -2"),
    (
        "bad.toml",
        "[sources]\npositions = [[1.5, 0.5]]",
        "bad.toml: sources.positions[0]: (1.5, 0.5) is outside",
    ),
    ("bad.toml", "[control]\nkp = nan", "bad.toml: control.kp: must be finite, got nan"),
    (
        "bad.toml",
        "[policy]\nalgorithm = 'voronoi'",
        "bad.toml: policy.algorithm: unknown value 'voronoi'",
    ),
    (
        "bad.toml",
        "[network]\nlos = 0.3",
        "bad.toml: network.los: unknown key. Available keys: loss, delay, sensor_range, "
        "robot_range, eternal_in_range, link_loss, seed",
    ),
    ("bad.toml", "[network]\nloss = 1.2", "bad.toml: network.loss: must be at most 1, got 1.2"),
    ("bad.toml", "network = 0.3", "bad.toml: network: must be a table"),
]


@pytest.mark.parametrize(("name", "text", "message"), BAD)
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, name, text, message):
    path = tmp_path / name
    if text is not None:
        path.write_text(text)
    out = tmp_path / "out"
    code, _, err = _run(["run", path, "--out", out], capsys)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("masnet-mj: ") and message in err
    assert not out.exists()


def test_bad_override_via_set(tmp_path, scenario_dir, capsys):
    out = tmp_path / "out"
    code, _, err = _run(
        ["run", scenario_dir / "paper-static-cvt.toml", "--out", out, "--set", "robots.count=0"],
        capsys,
    )
    assert code == 2
    assert err == "masnet-mj: --set: robots.count: must be positive, got 0\n"
    assert not out.exists()


def test_unwritable_out_is_an_error_before_the_run(tmp_path, scenario_dir, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, stdout, err = _run(
        ["run", scenario_dir / "paper-static-cvt.toml", "--out", blocker / "sub"], capsys
    )
    assert code == 2 and "cannot be written (Not a directory)" in err and stdout == ""


def test_console_script_exits_2_without_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "masnet_mj", "run", str(tmp_path / "none.toml")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().endswith("none.toml: file not found")


def test_a_reader_that_stops_early_is_no_error(tmp_path, scenario_dir):
    # masnet-mj run ... | head: the reader has gone before the summary is printed
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "masnet_mj",
            "run",
            str(scenario_dir / "paper-static-cvt.toml"),
            "--duration",
            "0.5",
            "--out",
            str(tmp_path / "o"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None and process.stderr is not None
    process.stdout.close()
    err = process.stderr.read()
    assert process.wait(timeout=120) == 0 and "Traceback" not in err, err
    assert (tmp_path / "o" / "summary.json").exists()
