"""Today's numbers, pinned bit for bit: every path added later must leave them exactly as they are.

The hashes cover the objectives, divergence times and state traces of a batch of random gains (a
zero row that drifts away, the conventional gains) in four configurations; they were taken from the
model before scenario sets existed. A change to the kernel that alters one bit of them fails here.
"""
import hashlib

import numpy as np
import pytest

from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_UPPER, QuadrotorParams, Scenario, rollout
from dronetune_ros.optim import minimize
from dronetune_ros.optim.drone import DroneTuningProblem

GAINS = np.vstack([np.random.default_rng(4).uniform(0.0, 1.0, (15, 8)) * GAIN_UPPER, np.zeros(8), CONVENTIONAL_GAINS])
CASES = {
    'pd': (QuadrotorParams(), Scenario(), None,
           '00eefdc31f31c564a8e68feb767687e859c798a4f8aa059c03d09deba74b49b3'),
    'pid': (QuadrotorParams(), Scenario(), [0.3, 0.2, 0.1, 0.4],
            '9310cb45ebdcff2cf23198c07bd3bb424732a7fcbcc9172efe69a7362c32d98b'),
    'pid-rotors-850': (QuadrotorParams(rotor_model=True, rotor_speed_max=850.0), Scenario(), [0.3, 0.2, 0.1, 0.4],
                       '7cfb8969e0bcb0171aa9b04dcbe13474525fefb29b9275382589a38ef322255c'),
    'substeps-reference': (QuadrotorParams(inertia=(3.1e-3, 5.3e-3, 8.9e-3)),
                           Scenario(substeps=3, reference=(0.1, -0.1, 0.2, 0.5)), None,
                           '2119d3dbedf7c55cdf6665fdfe8ea131302a74f98d03278bff0cfe386d7f6ea2'),
}


@pytest.mark.parametrize('name', CASES)
def test_rollout_numbers_are_bitwise_today_s(name):
    params, scenario, ki, digest = CASES[name]
    r = rollout(GAINS, params, scenario, ki=ki, traces=True)
    data = r.objectives.tobytes() + r.divergence_time.tobytes() + np.nan_to_num(r.traces.states, nan=7.0).tobytes()
    assert r.diverged.any()
    assert hashlib.sha256(data).hexdigest() == digest


def test_conventional_cost_is_bitwise_today_s():
    r = rollout(CONVENTIONAL_GAINS)
    assert [v.hex() for v in r.objectives[0]] == ['0x1.0c701a02163a7p-4', '0x1.01e72ffdc3ef1p-4',
                                                  '0x1.0a94c4e5340ffp-4', '0x1.989a9d83f6e64p-3']
    assert r.cost[0] == 0.39309815289721106


def test_paper_run_is_bitwise_today_s():
    result = minimize(DroneTuningProblem(), 'aggregate_bbo', seed=1, initial=CONVENTIONAL_GAINS)
    assert result.cost == 0.20084407820324074
    assert [x.hex() for x in result.x] == [
        '0x1.1e4f1f992e671p+4', '0x1.268c9964b5ca8p+2', '0x1.3fb033458c6f2p+3', '0x1.f7778a0c91722p+1',
        '0x1.3ec3e2e432917p+3', '0x1.526a6ce579ce3p+2', '0x1.728c306921bd9p+1', '0x1.9c6501b1e0bc8p+0']
