"""The motor option of the drive (src/bunker_exudyn/physics/motor.py): a straight run at a 10 rad/s command on
linoleum with an envelope too weak for it, against its closed form.

Envelope at the sprocket: T_max(w) = N eta min(T_peak, P / (N |w|)) with N = 18, eta = 0.9,
T_peak = 20 / (N eta) N m (20 N m at the sprocket, above the 11.8 N m of steady driving: the
start is torque-limited) and P = N T_peak x 5 rad/s (corner at 5 rad/s; 100 W at the sprocket,
below the 118 W that 10 rad/s needs: the run cannot reach the command). The ideal speed source
reaches 10 rad/s within 0.3 s (tests/integration/test_straight.py).
"""
from __future__ import annotations

import numpy as np
import pytest

from bunker_exudyn.physics.motor import MotorEnvelope
from bunker_exudyn.simulation.study import Study, straight_inputs
from bunker_exudyn.params.soils import load_soil
from bunker_exudyn.params.terrain import FlatTerrain

RATIO, EFFICIENCY = 18.0, 0.9
PEAK = 20.0 / (RATIO * EFFICIENCY)
POWER = RATIO * PEAK * 5.0


@pytest.fixture(scope="module")
def run(params):
    motor = params.replace_values({"drive.source": "motor", "drive.motor_gear_ratio": RATIO,
                                   "drive.motor_gear_efficiency": EFFICIENCY, "drive.motor_peak_torque_N_m": PEAK,
                                   "drive.motor_rated_power_W": POWER})
    study = Study("straight", motor, FlatTerrain(load_soil("linoleum")), straight_inputs(10.0, 0.8, start_s=0.0),
                  duration_s=0.8, settle_s=0.3, record_element_fields=False)
    result = study.run()
    assert result.completed, result.status
    return result


def test_torque_follows_the_envelope_and_the_speed_drops(run):
    """Where the command is not reached the chain torque equals T_max(w) (the clip, to 1e-9:
    the recorded torque is the user function's value), never exceeds it, and the sprocket
    falls short of the command; the power at the sprocket then equals eta P above the corner."""
    envelope = MotorEnvelope(POWER, PEAK, RATIO, EFFICIENCY)
    t = run["time_s"]
    for side in ("right", "left"):
        speed = run[f"{side}/sprocket_speed_rad_per_s"]
        torque = run[f"{side}/sprocket_torque_N_m"]
        cap = np.array([envelope.sprocket_torque_limit_N_m(w) for w in speed])
        assert np.all(np.abs(torque) <= cap * (1.0 + 1e-9))
        driving = (t > 0.02) & (speed < 9.0)
        assert driving.sum() > 50
        np.testing.assert_allclose(torque[driving], cap[driving], rtol=1e-9)
        assert speed[t > 0.6].max() < 9.0  # 100 W cannot drive it at 10 rad/s
        above = driving & (speed > 5.5)
        assert above.sum() > 5
        np.testing.assert_allclose(torque[above] * speed[above], EFFICIENCY * POWER, rtol=1e-9)
    assert run["chassis/velocity_vehicle_m_per_s"][-1, 0] > 0.2  # it drives, slower


def test_torque_limited_start_accelerates_slower_than_the_ideal_source(run):
    """20 N m per side and ~11 N m of resistance leave ~1 m/s^2 (180 kg, r = 0.0856 m): after
    0.2 s the speed is ~0.2 m/s, where the ideal source is at 0.86 m/s."""
    t = run["time_s"]
    v = run["chassis/velocity_vehicle_m_per_s"][:, 0]
    assert 0.08 < np.interp(0.2, t, v) < 0.4
