"""The motor option of the drive: the speed commands through a speed controller whose torque the
motors' torque-speed envelope limits (Drive.source = "motor").

The paper drives each sprocket by an ideal speed source through the chain (docs/authors_model.md §3.5): the
chain, a torsional spring-damper K (theta_ref - phi) + D (w_ref - w) on the integrated command,
is a PI speed controller with gains K [N m/rad] and D [N m s/rad] and no torque limit. The
motor option keeps that law as the robot's speed controller (its real gains are not documented)
and saturates it at the envelope of the motor behind the gear (ratio N, efficiency eta):

    |T_sprocket| <= T_max(w) = N eta min(T_peak, P_rated / (N |w|)),

constant torque up to the corner speed P_rated / (N T_peak) at the sprocket, constant power
above it. While saturated, the controller's integral (the reference angle) is held at the limit
(integrator clamping before every step, :func:`anti_windup_offset`), so the vehicle does not surge
when the load drops. Left out: the rotor inertia behind the gear, the current loop, the
battery; the efficiency is applied to the envelope only (the drive work is measured at the
sprocket, see bunker_exudyn.simulation.energy).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from bunker_exudyn.params.vehicle import Drive


@dataclass(frozen=True)
class MotorEnvelope:
    """Torque limit at the sprocket of one motor and gear (see the module docstring)."""

    rated_power_W: float
    peak_torque_N_m: float
    gear_ratio: float
    gear_efficiency: float

    @classmethod
    def of(cls, drive: Drive) -> "MotorEnvelope":
        return cls(drive.motor_rated_power_W, drive.motor_peak_torque_N_m, drive.motor_gear_ratio,
                   drive.motor_gear_efficiency)

    def sprocket_torque_limit_N_m(self, sprocket_speed_rad_per_s: float) -> float:
        """T_max(w) = N eta min(T_peak, P_rated / (N |w|)) at the sprocket speed w. [N m]"""
        motor_speed = self.gear_ratio * abs(sprocket_speed_rad_per_s)
        torque = self.peak_torque_N_m
        if motor_speed * torque > self.rated_power_W:
            torque = self.rated_power_W / motor_speed
        return self.gear_ratio * self.gear_efficiency * torque

    @property
    def corner_speed_rad_per_s(self) -> float:
        """Sprocket speed above which the rated power limits the torque. [rad/s]"""
        return self.rated_power_W / (self.gear_ratio * self.peak_torque_N_m)


def controller_torque(rotation_rad: float, speed_rad_per_s: float, stiffness: float, damping: float,
                      offset_rad: float, speed_offset_rad_per_s: float) -> float:
    """The chain law K (phi - offset) + D (w - w_ref) as Exudyn's torsional spring-damper applies
    it (the sprocket receives its negative). [N m]"""
    return stiffness * (rotation_rad - offset_rad) + damping * (speed_rad_per_s - speed_offset_rad_per_s)


def make_drive_user_function(envelope: MotorEnvelope) -> Callable:
    """Exudyn torsional user function of the chain with the motor option: the chain law clipped
    to +-T_max(w). The command speed is the connector's ``velocityOffset`` (set before every step
    by the drive reference)."""

    def user_function(mbs, t, item_index, rotation, angular_velocity, stiffness, damping, offset):
        speed_offset = mbs.GetObjectParameter(item_index, "velocityOffset")
        torque = controller_torque(rotation, angular_velocity, stiffness, damping, offset, speed_offset)
        cap = envelope.sprocket_torque_limit_N_m(angular_velocity)
        return cap if torque > cap else (-cap if torque < -cap else torque)

    return user_function


def anti_windup_offset(offset_rad: float, predicted_rotation_rad: float, stiffness: float, cap_N_m: float) -> float:
    """The reference angle clamped so that the controller's integral part K (phi - offset) stays
    within +-cap at the rotation predicted for the end of the coming step (integrator clamping;
    the damping part adds to it and the user function clips the sum): the offset itself while
    |K (phi - offset)| <= cap, else phi -+ cap / K. [rad]"""
    reach = cap_N_m / stiffness
    return min(max(offset_rad, predicted_rotation_rad - reach), predicted_rotation_rad + reach)
