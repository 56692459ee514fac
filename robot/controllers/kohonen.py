"""The biologically inspired Kohonen control of the SoftArm (Schulten & Zeller eqs. [4]-[10];
Coiton et al. 1991).

A sensory layer S (a Kohonen sheet) receives U = [r, Theta]: the exteroceptive
input r = [x1, x2, x3, x4] (eq. [4], the camera coordinates, normalised by the
image size) and the proprioceptive input Theta = [theta_1, theta_2, theta_3]
(eq. [5], the encoders, normalised by their ranges).  Each neuron j carries a
motor vector V_j (eq. [6], the pressure differences, normalised to the
pressure box).  Learning is random exploration: a random command u moves the
arm, the resulting U is presented, the winner s and its neighbours move
towards U and their V_j towards u by the same rule (eq. [7] with eqs. [8]-[10]).
This is :class:`cortexsim.SOM` with ``n_match = 7``: the first seven dimensions
choose the winner, the motor dimensions are outputs moved by eq. [7].

Goal-directed movement: present [r_target, Theta_current], send V_s of the
winner, read the new Theta, and repeat until the gripper is within tolerance
of the target, the same neuron wins twice in a row, or ten iterations pass.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cortexsim import SOM

from .base import Policy, Reach, ReachSteps, run_reach
from .plant import ArmPlant, Observation

CAMERA_DIM = 4


class KohonenController(Policy):
    """Sensory-motor Kohonen map: winner on [r, Theta], motor output V_s."""

    kind = "kohonen"

    def __init__(self, settings: dict[str, Any], n_outputs: int, joint_range: np.ndarray,
                 image_size: tuple[int, int], pressure_box: np.ndarray, seed: int = 0):
        c = settings["controller"]
        self.settings = settings
        self.joint_range = np.asarray(joint_range, np.float64)
        self.image_size = np.array(image_size * 2, np.float64)  # (W, H, W, H)
        self.box = np.asarray(pressure_box, np.float64)
        self.n_match = CAMERA_DIM + len(self.joint_range)
        rng = np.random.default_rng([seed, 4])
        # Random initial weights over the normalised ranges (Schulten & Zeller: "all components of
        # V are assigned random values"); the visual part scaled by visual_weight.
        w = rng.uniform(0.0, 1.0, (c["shape"][0] * c["shape"][1], self.n_match + n_outputs))
        w[:, :CAMERA_DIM] *= c["visual_weight"]
        self.som = SOM(tuple(c["shape"]), self.n_match + n_outputs, topology="plane", sigma=c["sigma"],
                       epsilon=c["epsilon"], n_steps=c["n_steps"], init=w, random_state=seed,
                       n_match=self.n_match).initialize()

    # ------------------------------------------------------------ encoding
    def sensory(self, pixels: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """U = [r, Theta] (eqs. [4], [5]), normalised to [0, 1] (r scaled by visual_weight)."""
        r = np.asarray(pixels, np.float64) / self.image_size * self.settings["controller"]["visual_weight"]
        lo, hi = self.joint_range[:, 0], self.joint_range[:, 1]
        return np.concatenate([r, (np.asarray(joints, np.float64) - lo) / (hi - lo)])

    def _motor_to_pressure(self, v: np.ndarray) -> np.ndarray:
        return self.box[:, 0] + np.asarray(v, np.float64) * (self.box[:, 1] - self.box[:, 0])

    def _pressure_to_motor(self, p: np.ndarray) -> np.ndarray:
        return (np.asarray(p, np.float64) - self.box[:, 0]) / (self.box[:, 1] - self.box[:, 0])

    def motor_vector(self, j: int) -> np.ndarray:
        """V_j (eq. [6]) as pressure differences (bar)."""
        w = self.som.weights_.reshape(self.som.n_units, -1)
        return self._motor_to_pressure(w[j, self.n_match:])

    # ------------------------------------------------------------- movement
    def reach(self, plant: ArmPlant, target_px: np.ndarray, target_position: np.ndarray | None = None,
              n_corrections: int | None = None) -> Reach:
        """Goal-directed movement to the target seen at ``target_px`` (``target_position`` unused:
        the map sees only pixels and encoders); ``n_corrections`` overrides the preset's."""
        return run_reach(self.reach_steps(target_px, plant.observe().joints, n_corrections), plant.move)

    def policy_steps(self, target_px: np.ndarray, start: Observation, info: Mapping[str, Any]) -> ReachSteps:
        """The reach loop for :meth:`act` from the encoders of ``start`` (``policy_options``:
        ``n_corrections``)."""
        return self.reach_steps(target_px, start.joints, **self.policy_options)

    def reach_steps(self, target_px: np.ndarray, joints: np.ndarray, n_corrections: int | None = None) -> ReachSteps:
        """:meth:`reach` as a generator of commands, from the encoder angles ``joints``."""
        c = self.settings["controller"]
        n_iter = 1 + (c["n_corrections"] if n_corrections is None else n_corrections)
        u = np.asarray(target_px, np.float64)
        out, previous = Reach(), -1
        for _ in range(n_iter):
            s = int(self.som.predict(self.sensory(u, joints)[None, :])[0])
            if s == previous:   # the same neuron twice: the iteration has converged
                break
            previous = s
            sent, obs = yield self.motor_vector(s)
            err = out.record(sent, obs, u)
            joints = obs.joints
            if err <= c["tolerance_px"]:
                break
        return out

    def train_trial(self, plant: ArmPlant, target_px: np.ndarray | None, rng: np.random.Generator) -> Reach:
        """Random exploration: a random command, then eq. [7] on [U, u] (the target is not used)."""
        command = rng.uniform(self.box[:, 0], self.box[:, 1])
        sent, obs = plant.move(command)
        out = Reach()
        out.record(sent, obs, obs.pixels if target_px is None else target_px)
        if obs.visible:
            x = np.concatenate([self.sensory(obs.pixels, obs.joints), self._pressure_to_motor(sent)])
            self.som.partial_fit(x[None, :])
        return out

    # ---------------------------------------------------------- persistence
    def get_state(self) -> dict[str, np.ndarray]:
        """The sheet's weights, step count, random seed and periods (arrays)."""
        st = self.som.get_state()
        return {"weights": np.asarray(st["weights"]), "t": np.asarray(st["t"]), "seed": np.asarray(st["seed"]),
                "periods": np.asarray(st["periods"])}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Load the arrays of :meth:`get_state`."""
        self.som.set_state({"weights": state["weights"], "t": int(state["t"]), "seed": int(state["seed"]),
                            "periods": state["periods"]})

    @property
    def steps(self) -> int:
        """Learning steps (exploration trials) taken."""
        return int(self.som.t_)
