"""ALIP: angular-momentum linear inverted pendulum (Gong & Grizzle 2021; seed paper eq. 2).

State (x, L): x is the CoM position relative to the stance contact point [m], L the angular
momentum about the contact point [kg m^2/s] (pitch component for sagittal motion). Dynamics

    x_dot = L / (m H),     L_dot = m g x,

with total mass m [kg] and constant CoM height H [m]; omega = sqrt(g / H) [1/s]. Every function
broadcasts over numpy arrays.
"""

import numpy as np

GRAVITY = 9.81  # m/s^2


def omega(height: float) -> float:
    """Natural frequency sqrt(g/H) [1/s]."""
    return float(np.sqrt(GRAVITY / height))


def dynamics_matrix(mass: float, height: float) -> np.ndarray:
    """A in d/dt (x, L) = A (x, L), shape (2, 2)."""
    return np.array([[0.0, 1.0 / (mass * height)], [mass * GRAVITY, 0.0]])


def propagate(x, L, t, mass: float, height: float):
    """Closed-form ALIP flow: (x(t), L(t)) from (x(0), L(0)) after time t [s]."""
    w = omega(height)
    c, s = np.cosh(w * t), np.sinh(w * t)
    mhw = mass * height * w
    return c * x + s / mhw * L, mhw * s * x + c * L


def predict_end_of_step_L(x, L, t_remaining, mass: float, height: float):
    """L at the end of the current step, t_remaining [s] from now."""
    return propagate(x, L, t_remaining, mass, height)[1]


def periodic_L(speed, step_duration: float, mass: float, height: float):
    """L at touchdown of the symmetric periodic gait of average speed `speed` [m/s].

    Step length s = v T, x runs from -s/2 to s/2, so L* = m H w (s/2) coth(w T / 2).
    """
    w = omega(height)
    return mass * height * w * (speed * step_duration / 2.0) / np.tanh(w * step_duration / 2.0)


def foot_placement(L_end, L_des, step_duration: float, mass: float, height: float):
    """One-step-ahead foot placement (Gong & Grizzle 2021).

    Given L_end, the predicted L at the coming touchdown (L is continuous through the impact),
    returns u, the next contact point relative to the CoM [m], such that the ALIP reaches
    L_des at the end of the next step: L_des = -m H w sinh(w T) u + cosh(w T) L_end.
    """
    w = omega(height)
    return (np.cosh(w * step_duration) * L_end - L_des) / (
        mass * height * w * np.sinh(w * step_duration)
    )
