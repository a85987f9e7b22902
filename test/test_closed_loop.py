"""The closed loop linearised about hover: per-axis poles against the PD polynomials, decoupling, responses."""
import numpy as np
import pytest

from dronetune_ros.stability import axis_poles, coupling, initial_response, step_jacobian
from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_NAMES, QuadrotorParams, Scenario
from dronetune_ros.report import paper

FINE = Scenario(dt=0.0002, duration=0.2)    # a short sample time: the sampled loop tends to the continuous one


def polynomial_roots(gains, axis, params=QuadrotorParams()):
    kp, kd = gains[GAIN_NAMES.index(f'kp_{axis}')], gains[GAIN_NAMES.index(f'kd_{axis}')]
    damping = kd + (params.drag[2] / params.mass if axis == 'z' else 0.0)
    return np.sort_complex(np.roots([1.0, damping, kp]))


@pytest.mark.parametrize('gains', [CONVENTIONAL_GAINS, np.array(paper.GAINS_PSO), np.array(paper.GAINS_BBO)])
def test_poles_are_those_of_luukkonens_pd_law(gains):
    poles = axis_poles(gains, scenario=FINE)
    for axis in ('phi', 'theta', 'psi', 'z'):
        assert np.sort_complex(poles[axis].poles) == pytest.approx(polynomial_roots(gains, axis), rel=5e-3)


def test_the_papers_pso_theta_gains_have_a_slow_pole():
    theta = axis_poles(np.array(paper.GAINS_PSO))['theta']
    assert theta.poles[0].real == pytest.approx((-10 + np.sqrt(100 - 4 * 2.7624)) / 2, rel=2e-3)   # -0.28 1/s
    assert theta.damping == 1.0 and theta.time_constant > 3.0
    conventional = axis_poles(CONVENTIONAL_GAINS)['theta']
    assert conventional.damping == pytest.approx(1.75 / (2 * np.sqrt(6)), rel=0.02)


def test_axes_decouple_about_hover_and_the_jacobian_is_the_models():
    assert coupling(CONVENTIONAL_GAINS) < 1e-9
    J = step_jacobian(CONVENTIONAL_GAINS)
    assert J.shape == (12, 12)
    assert J[0, 0] == pytest.approx(1.0) and J[0, 3] == pytest.approx(Scenario().dt, rel=0.05)   # x <- vx dt


def test_initial_response_starts_at_x0_and_follows_the_slow_pole():
    theta = axis_poles(np.array(paper.GAINS_PSO))['theta']
    t = np.array([0.0, 5.0, 10.0])
    x = initial_response(theta, -0.7, t)
    assert x[0] == pytest.approx(-0.7)
    assert x[2] / x[1] == pytest.approx(np.exp(theta.poles[0].real * 5.0), rel=1e-3)   # the fast mode has died
