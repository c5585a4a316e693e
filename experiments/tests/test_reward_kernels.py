"""experiments.reward_kernels: where a kernel is steep and where it is saturated, on hand-made errors."""

import numpy as np
import pytest

from experiments.reward_kernels import SATURATED, relative_slope, term_report
from experiments.training_power import kernel_slope


def test_relative_slope_is_the_kernel_slope_over_its_peak():
    beta = 1.0 / 40.0**2
    x = np.array([5.0, 28.0, 60.0, 150.0])
    peak = kernel_slope(np.array([1.0 / np.sqrt(2 * beta)]), 2.0, beta)[0]
    np.testing.assert_allclose(relative_slope(x, beta), kernel_slope(x, 2.0, beta) / peak, rtol=1e-12)
    assert relative_slope(np.array([1.0 / np.sqrt(2 * beta)]), beta)[0] == pytest.approx(1.0)


def test_beyond_three_x_star_the_slope_is_under_six_percent():
    beta = 0.5
    x_star = 1.0
    assert relative_slope(np.array([SATURATED * x_star]), beta)[0] < 0.06
    assert relative_slope(np.array([SATURATED * x_star * 0.9]), beta)[0] > 0.06


def test_term_report_counts_the_saturated_share():
    beta = 1.0 / 40.0**2  # x* = 28.3 N: saturated above 84.9 N
    errors = np.r_[np.zeros(60), np.full(30, 20.0), np.full(10, 180.0)]
    r = term_report(errors, 1.0, beta)
    assert r["saturated_share"] == pytest.approx(0.10)
    assert r["x_p50"] == 0.0 and 20.0 <= r["x_p90"] <= 180.0
    assert r["reward_mean"] == pytest.approx(0.6 + 0.3 * np.exp(-beta * 400) + 0.1 * np.exp(-beta * 180**2))
    assert 0.0 < r["relative_slope_mean"] < 1.0


def test_a_gated_term_reports_what_was_paid():
    errors = np.full(10, 0.5)
    paid = np.full(10, 0.2)  # e.g. the energy kernel times the tracking gate
    assert term_report(errors, 1.0, 0.5, paid)["reward_mean"] == pytest.approx(0.2)
    assert term_report(errors, 1.0, 0.5)["reward_mean"] == pytest.approx(np.exp(-0.125))


@pytest.mark.parametrize("module", ["reward_kernels", "training_power"])
def test_fewer_steps_than_warmup_are_refused_before_the_run_loads(module, capsys):
    import importlib

    main = importlib.import_module(f"experiments.{module}").main
    with pytest.raises(SystemExit) as e:
        main(["trot", "--run-dir", "/nonexistent", "--steps", "10", "--warmup", "50"])
    assert e.value.code == 2 and "must exceed --warmup" in capsys.readouterr().err
