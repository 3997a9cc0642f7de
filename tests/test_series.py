"""The series accumulator: spilled to disk, it holds the same rows as in memory."""

import numpy as np

from masnet_mj.scenario import load_scenario
from masnet_mj.series import SCALARS, SeriesAccumulator
from masnet_mj.simulation import Simulation


def test_spilled_series_equal_the_in_memory_ones(scenario_dir, tmp_path):
    states = []
    sim = Simulation(load_scenario(scenario_dir / "paper-dynamic-consensus.toml", duration=2.0))
    sim.run(observers=[states.append])
    memory = SeriesAccumulator(sim.n)
    spilled = SeriesAccumulator(sim.n, spill=tmp_path / "rows.f64", block_rows=7)
    for state in states:
        memory.add(state)
        spilled.add(state)
    spilled.close()
    assert len(spilled) == len(states) == 101
    np.testing.assert_array_equal(spilled.table(), memory.table())
    assert spilled.table().shape == (101, len(SCALARS) + sim.n)
    np.testing.assert_array_equal(spilled.column("h2"), [s.h2 for s in states])


def test_a_spilled_run_gives_the_same_result(scenario_dir, tmp_path):
    sim = Simulation(load_scenario(scenario_dir / "paper-static-cvt.toml", duration=1.0))
    plain, spilled = sim.run(), sim.run(spill=tmp_path / "rows.f64")
    assert plain.summary() | {"wall_time_s": 0, "safety_solve_ms_mean": 0} == spilled.summary() | {
        "wall_time_s": 0,
        "safety_solve_ms_mean": 0,
    }
    np.testing.assert_array_equal(plain.workloads, spilled.workloads)


class _FillingFile:
    """A spill file on a disk that fills after ``room`` bytes: the write that overflows fails
    after writing part of its bytes, as a real one does."""

    def __init__(self, path, room):
        self.handle, self.room = open(path, "wb"), room

    def write(self, data):
        if len(data) > self.room:
            self.handle.write(data[: self.room])
            self.room = 0
            raise OSError(28, "No space left on device")
        self.room -= len(data)
        return self.handle.write(data)

    def flush(self):
        self.handle.flush()

    def close(self):
        self.handle.close()


def test_a_spill_that_fills_the_disk_keeps_every_row_in_memory(scenario_dir, tmp_path):
    states = []
    sim = Simulation(load_scenario(scenario_dir / "paper-dynamic-consensus.toml", duration=2.0))
    sim.run(observers=[states.append])
    memory = SeriesAccumulator(sim.n)
    for state in states:
        memory.add(state)
    for room_blocks in (0, 1, 3):
        spill = tmp_path / f"rows{room_blocks}.f64"
        spilled = SeriesAccumulator(sim.n, spill=spill, block_rows=7)
        row_bytes = 8 * spilled.width
        # room for whole blocks and half a row more: the failing write writes part of it
        spilled._file = _FillingFile(spill, room_blocks * 7 * row_bytes + row_bytes // 2)
        for state in states:
            spilled.add(state)
        spilled.close()
        assert len(spilled) == len(states) == 101 and not spill.exists()  # back in memory
        np.testing.assert_array_equal(spilled.table(), memory.table())
