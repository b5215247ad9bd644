"""Identification of the reduced model from runs of the full model (``bunker-exudyn identify``).

The identification manoeuvre is a sequence of commanded (V, omega) steps that covers forward
speeds 0-0.8 m/s, yaw rates -1.2 to 1.2 rad/s, straight driving and a pivot turn. It shares no
segment with the validation inputs (fig15/fig20: V = 0.5, omega = 1; fig18: V = 0, omega = 1),
so the validation of the identified model on those inputs is out of sample.
"""
from __future__ import annotations

from bunker_exudyn.inputs import CommandStep

#: (start [s], V [m/s], omega [rad/s]) of the identification manoeuvre, result time.
IDENTIFICATION_STEPS: tuple[tuple[float, float, float], ...] = (
    (0.5, 0.5, 0.0),
    (2.5, 0.5, 0.5),
    (4.5, 0.8, -0.4),
    (6.5, 0.2, -1.0),
    (8.5, 0.0, 0.6),
    (10.5, 0.3, 1.2),
    (12.5, 0.65, -0.8),
)
#: Duration of the identification manoeuvre after settling [s].
IDENTIFICATION_DURATION_S = 14.5


def identification_commands() -> list[CommandStep]:
    """The identification manoeuvre as command steps (result time)."""
    return [CommandStep(t_s=t, v_m_per_s=v, omega_rad_per_s=w) for t, v, w in IDENTIFICATION_STEPS]
