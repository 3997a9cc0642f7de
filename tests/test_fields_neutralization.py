"""Neutralization: the spray removes gas at its rate, never below 0, within its tank."""

import math

import numpy as np
import pytest

from masnet_mj.fields import GasParameters, NeutralizationField, gas_grid
from masnet_mj.scenario import FieldConfig, GasConfig, RobotConfig, Scenario, SourceConfig
from masnet_mj.simulation import Simulation


def _params(**kw):
    base = dict(
        leak_rate=0.0,
        leak_until=None,
        diffusion=0.0,
        wind=(0.0, 0.0),
        decay_rate=0.0,
        spray_rate=0.01,
        spray_radius=0.05,
        tank=None,
    )
    base.update(kw)
    return GasParameters(**base)


def _top_hat(n=100, radius=0.04, level=0.5):
    xs = (np.arange(n) + 0.5) / n
    gx, gy = np.meshgrid(xs, xs)
    return np.where((gx - 0.5) ** 2 + (gy - 0.5) ** 2 <= radius**2, level, 0.0).ravel()


def test_a_single_sprayer_removes_a_puff_at_its_rate():
    initial = _top_hat()
    field = NeutralizationField(
        (100, 100), 1.0, _params(), 0.1, 0.0, initial, np.ones(0), 1, rate=50.0
    )
    q = field.total()
    dt, robot, working = 0.02, np.array([[0.5, 0.5]]), np.array([True])
    steps = math.ceil(q / (0.01 * dt))
    for k in range(1, steps):
        field.advance(dt, np.zeros((0, 2)), robot, working)
        # The whole puff lies within reach: R dt goes every period, exactly.
        assert field.total() == pytest.approx(q - 0.01 * dt * k, rel=1e-9)
    field.advance(dt, np.zeros((0, 2)), robot, working)
    assert field.total() == 0.0
    assert field.used[0] == pytest.approx(q, rel=1e-12)


def test_a_tank_stops_the_spray_when_it_is_empty():
    initial = _top_hat()
    field = NeutralizationField(
        (100, 100), 1.0, _params(tank=0.001), 0.1, 0.0, initial, np.ones(0), 1, rate=50.0
    )
    q = field.total()
    for _ in range(100):
        field.advance(0.02, np.zeros((0, 2)), np.array([[0.5, 0.5]]), np.array([True]))
    assert field.used[0] == pytest.approx(0.001, rel=1e-12)
    assert field.total() == pytest.approx(q - 0.001, rel=1e-9)


def test_a_failed_robot_does_not_spray():
    field = NeutralizationField(
        (100, 100), 1.0, _params(), 0.1, 0.0, _top_hat(), np.ones(0), 1, rate=50.0
    )
    q = field.total()
    field.advance(0.02, np.zeros((0, 2)), np.array([[0.5, 0.5]]), np.array([False]))
    assert field.total() == q


def test_the_simulation_cleans_a_puff_when_the_rates_predict():
    # One robot on a narrow puff, no spreading: proportional removal lowers the peak (1.0)
    # below s0 when the gas within reach falls to s0 times itself.
    scenario = Scenario(
        name="one-puff",
        duration=6.0,
        field=FieldConfig(amplitude=1.0, decay=2000.0, threshold=0.1),
        sources=SourceConfig(positions=((0.5, 0.5),)),
        robots=RobotConfig(count=1, positions=((0.5, 0.5),)),
        gas=GasConfig(model="neutralization", spray_rate=0.001, spray_radius=0.05),
    )
    sim = Simulation(scenario)
    model = sim.field_model
    assert isinstance(model, NeutralizationField)
    xs = model.xs
    disc = (xs[:, None] - 0.5) ** 2 + (xs[None, :] - 0.5) ** 2 <= 0.05**2
    within = float(model.initial[disc].sum() * model.cell_area)
    peak = float(model.initial.max())
    predicted = within * (1.0 - 0.1 / peak) / 0.001
    summary = sim.run().summary()
    assert summary["time_to_clean"] == pytest.approx(predicted, abs=0.02 + 1e-9)
    # It sprays on below the threshold until nothing is left within reach (6 s > within / R).
    assert summary["neutralizer_used"][0] == pytest.approx(within, rel=1e-9)


@pytest.mark.parametrize(("leak_until", "rate", "periods"), [(5.0, 50.0, 250), (0.2, 30.0, 6)])
def test_the_leak_lasts_the_whole_periods_of_leak_until(leak_until, rate, periods):
    # No spray, no spreading: each leaking period adds dt L exp(...) exactly, so the gas
    # counts the periods that leaked. A clock summing dt reads 4.999999999999981 < 5 after 250
    # periods of 0.02 s (0.19999999999999998 after 6 of 1/30 s) and would leak one more.
    dt = 1.0 / rate
    params = _params(leak_rate=0.05, leak_until=leak_until, spray_rate=0.0)
    source = np.array([[0.5, 0.5]])
    field = NeutralizationField(
        (20, 20), 1.0, params, 0.1, 0.0, None, np.array([10.0]), 1, rate=rate
    )
    per_period = float(
        dt * gas_grid.leak_footprint(field.xs, field.ys, source, 0.05, np.array([10.0])).sum()
    )
    for _ in range(periods + 20):
        field.advance(dt, source, np.array([[0.0, 0.0]]), np.array([True]))
    assert field.gas.sum() == pytest.approx(periods * per_period, rel=1e-12)
    assert field.leak_periods == periods
