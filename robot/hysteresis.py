"""Pressure-dependent dry friction of the rubbertuators: Maxwell-slip hysteresis.

The braid of a McKibben muscle rubs on its rubber tube with a force
proportional to the tension (Chou & Hannaford 1996 attribute the muscle's
hysteresis to this Coulomb friction).  Reflected to the joint through the
sprocket of radius ``r`` the friction torque saturates at

    tau_max = mu r (T_ag + T_ant),

which grows with the mean pressure like the stiffness does.

Plain Coulomb friction in MuJoCo (``frictionloss``) is a soft constraint that
lets a joint creep under any sustained load, so it forgets its position and
a slow sweep shows no loop.  A Maxwell-slip model (Iwan 1966; Lampaert et al.
2002) has true stiction and position memory: ``N`` elements in parallel, each
a spring in series with a slider.  Element ``i`` has slider position ``z_i``
and slips when stretched beyond ``delta_i = delta_max i / N``:

    z_i <- clip(z_i, q - delta_i, q + delta_i),
    tau_h = -(tau_max / N) sum_i (q - z_i) / delta_i.

Each element carries at most ``tau_max / N``; after a reversal the torque
goes from ``+tau_max`` to ``-tau_max`` within ``2 delta_max`` of travel (the
presliding range), giving rounded loop corners.  Because spring stiffness and
break torque both scale with ``tau_max`` the slip condition is purely
kinematic and the loop width in angle, ``~ 2 tau_max / K``, is nearly
independent of the mean pressure (both scale with it).
"""

from __future__ import annotations

import numpy as np


class MaxwellSlip:
    def __init__(self, n_dofs: int, n_elements: int, presliding_range: float, enabled: bool = True):
        self.enabled = enabled
        self.delta = presliding_range * np.arange(1, n_elements + 1) / n_elements  # (N,)
        self.z = np.zeros((n_dofs, n_elements))

    def reset(self, q: np.ndarray) -> None:
        """Relaxed elements (no stored torque) at joint angles ``q``."""
        self.z[:] = np.asarray(q, dtype=float)[:, None]

    def torque(self, q: np.ndarray, tau_max: np.ndarray) -> np.ndarray:
        """Update the sliders for angles ``q`` (n,) and return the friction torques (n,)."""
        if not self.enabled:
            return np.zeros_like(q)
        qc = q[:, None]
        np.clip(self.z, qc - self.delta, qc + self.delta, out=self.z)
        stretch = (qc - self.z) / self.delta
        return -tau_max * stretch.mean(axis=1)
