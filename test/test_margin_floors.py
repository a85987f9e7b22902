"""Margin floors of a flight stack's tuning: the quick grid reading of the margins agrees with
python-control's, the discretised loops with python-control's c2d, and a candidate whose loops fall below
the floors is penalised by its shortfall, the same wherever it is evaluated."""
from dataclasses import replace

import numpy as np
import pytest

from dronetune_ros.controllers.ardupilot import margins as apm, parameters as app
from dronetune_ros.controllers.px4 import margins as pxm, parameters as pxp
from dronetune_ros.model import QuadrotorParams, Scenario
from dronetune_ros.model.params import with_vehicle
from dronetune_ros.optim.drone import DroneTuningProblem, MarginFloors
from dronetune_ros.scenarios import ScenarioSet
from dronetune_ros.stability.margins import grid_margins, response_margins, zoh_response
from dronetune_ros.tuning.settings import TuningSettings

X500 = replace(with_vehicle(QuadrotorParams(), 'x500'), rotor_model=True, torque_input='body')


def test_the_loops_discretised_at_once_equal_python_controls_c2d():
    import control as ct
    omega = np.logspace(-2, 2.5, 300)
    for integrators, tau in ((1, 0.02), (2, 0.02), (1, 0.0), (2, 0.0)):
        n = integrators + (tau > 0)
        A, B = np.eye(n, k=1), np.zeros((n, 1))
        if tau:
            A[-1, -1], B[-1, 0] = -1.0 / tau, 37.0 / tau
        else:
            B[-1, 0] = 37.0
        C = np.eye(1, n)
        theirs = ct.c2d(ct.ss(A, B, C, [[0.0]]), 0.004, 'zoh')(np.exp(1j * omega * 0.004))
        assert np.allclose(zoh_response(omega, 0.004, 37.0, tau, integrators), theirs, rtol=1e-10, atol=0)


@pytest.mark.parametrize('family, gains', [
    (pxm, pxp.defaults(X500)), (pxm, pxp.vector({'MC_ROLLRATE_P': 0.4, 'MC_ROLLRATE_D': 0.009}, pxp.defaults(X500))),
    (apm, app.defaults(X500)), (apm, app.frame_tune(X500))])
def test_the_grid_reading_of_the_margins_agrees_with_python_controls(family, gains):
    omega, loops = family.axis_loops(gains, X500, 0.004, delay_steps=3, motor_time_constant=0.025)
    for pair in loops.values():
        for response in pair.values():
            exact, quick = response_margins(omega, response), grid_margins(omega, response)
            for name, value in zip(('phase_margin_deg', 'gain_margin_db'), quick):
                assert (value is None) == (exact[name] is None)
                assert value is None or value == pytest.approx(exact[name], abs=0.01)


def test_a_candidate_below_the_floors_is_worse_by_its_shortfall_and_one_above_them_is_as_it_was():
    scenario = Scenario(controller='px4', dt=0.004, duration=2.0)
    nominal = ScenarioSet.nominal(X500, scenario)
    tuned = ('MC_ROLLRATE_P', 'MC_PITCHRATE_P')
    free = DroneTuningProblem(scenarios=nominal, tuned=tuned)
    floors = DroneTuningProblem(scenarios=nominal, tuned=tuned, margin_floors=(45.0, 6.0))
    X = np.array([[0.15, 0.15], [0.5, 0.15]])   # PX4's default and a roll P whose loop falls short at 0 delay
    short = floors.floors.shortfall(X)
    assert short[0] == 0.0 and short[1] > 0.0
    F, G = free.evaluate(X), floors.evaluate(X)
    assert np.array_equal(G[0], F[0])
    assert np.allclose(G[1] - F[1], MarginFloors.PENALTY * short[1] * np.abs(floors.reference_point), rtol=1e-12)
    assert np.array_equal(floors.reference_point, free.reference_point)


def test_margin_floors_are_a_flight_stacks_and_within_their_ranges():
    with pytest.raises(ValueError, match="min_phase_margin floors the loops of a controller family's tuning"):
        TuningSettings(min_phase_margin=45.0)
    with pytest.raises(ValueError, match='min_gain_margin must be >= 0 and <= 40, got 60'):
        TuningSettings(params=X500, scenario=Scenario(controller='px4'), min_gain_margin=60.0)
    s = TuningSettings(params=X500, scenario=Scenario(controller='px4'), min_phase_margin=45, min_gain_margin=6.0)
    assert s.margin_floors == (45.0, 6.0) and s.fingerprint()['min_phase_margin'] == 45.0


def test_the_floors_apply_at_the_latency_asked_for_and_a_longer_one_costs_more_of_a_short_loop():
    scenario = Scenario(controller='px4', dt=0.004, duration=2.0)
    nominal = ScenarioSet.nominal(X500, scenario)
    s = TuningSettings(params=X500, scenario=scenario, min_phase_margin=45.0, margin_delay_steps=4,
                       tuned=('MC_ROLLRATE_P',))
    assert s.margin_conditions['delay_steps'] == 4 and s.fingerprint()['margin_delay_steps'] == 4
    assert TuningSettings(params=X500, scenario=scenario).margin_conditions is None   # the set's own
    X = np.array([[0.15]])
    near = DroneTuningProblem(scenarios=nominal, tuned=('MC_ROLLRATE_P',), margin_floors=(45.0, 6.0)).floors
    far = DroneTuningProblem(scenarios=nominal, tuned=('MC_ROLLRATE_P',), margin_floors=(45.0, 6.0),
                             margin_conditions=s.margin_conditions).floors
    assert far.conditions['delay_steps'] == 4 and far.shortfall(X)[0] > near.shortfall(X)[0]
    with pytest.raises(ValueError, match='margin_delay_steps must be an integer'):
        TuningSettings(params=X500, scenario=scenario, margin_delay_steps=2.5)


def test_the_floors_apply_at_the_motor_lag_asked_for_which_moves_the_shortfall():
    """A held-out set's slowest motor (0.0266 s for config/px4_x500_holdout.yaml) is not the tuning set's (0.025 s):
    ``margin_motor_time_constant`` holds the floors there, as ``margin_delay_steps`` does for latency. The shortfall
    is not monotonic in the lag (a faster motor raises the crossover into the delay's phase loss): pinned here."""
    scenario = Scenario(controller='px4', dt=0.004, duration=2.0)
    nominal = ScenarioSet.nominal(X500, scenario)
    s = TuningSettings(params=X500, scenario=scenario, min_phase_margin=45.0, margin_delay_steps=4,
                       margin_motor_time_constant=0.0125, tuned=('MC_ROLLRATE_P',))
    assert s.margin_conditions == {'delay_steps': 4, 'motor_time_constant': 0.0125}
    assert s.fingerprint()['margin_motor_time_constant'] == 0.0125
    assert 'margin_motor_time_constant' not in TuningSettings(params=X500, scenario=scenario, min_phase_margin=45.0,
                                                              tuned=('MC_ROLLRATE_P',)).fingerprint()

    def shortfall(motor: float) -> float:
        conditions = {'delay_steps': 4, 'motor_time_constant': motor}
        return DroneTuningProblem(scenarios=nominal, tuned=('MC_ROLLRATE_P',), margin_floors=(45.0, 6.0),
                                  margin_conditions=conditions).floors.shortfall(np.array([[0.15]]))[0]
    fast, slow, slower = shortfall(0.0125), shortfall(0.025), shortfall(0.04)   # measured: 11.9, 2.7, 2.1
    assert fast > 2 * slow and slow > slower > 0
    with pytest.raises(ValueError, match='margin_motor_time_constant'):
        TuningSettings(params=X500, scenario=scenario, margin_motor_time_constant=2.0)
