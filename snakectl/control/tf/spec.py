"""Settings of the TF tracking law: what a scenario's ``controller: {type: tf, ...}`` holds."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, PrivateAttr

from snakectl.core.spec import Spec, bounded

#: Shaping parameters are dimensionless and of order 1 (the paper's); 100 is far beyond any
#: transverse function whose values the joints, confined to (-pi, pi), could follow.
_Shape = bounded(0.0, 100.0)
#: Gains, 1/s: at 1e4 a 1e5 Hz loop still takes ten steps per time constant.
_Gain = bounded(0.0, 1e4)

#: The law's variants: ``section5`` as in the paper's simulation, ``full`` pre-compensated.
VARIANTS = ("section5", "full")


class TFSpec(Spec):
    """Transverse-function shaping of Section V (dimensionless)."""

    eps: _Shape = 1.0
    """Overall size epsilon of the transverse function (its image shrinks to 0 with eps); every shaping
    parameter is in (0, 100].
    """
    eps31: _Shape = 0.4
    """Amplitude of tau along Z1."""
    eps32: _Shape = 0.8
    """Amplitude of tau along Z2."""
    eps54: _Shape = 0.4
    """Amplitude of nu."""
    d2: _Shape = 2.0
    """Anisotropy of nu (d2 = d3 = 1 gives (33))."""
    d3: _Shape = 1.0
    """Anisotropy of nu."""

    def packed(self) -> np.ndarray:
        """(eps, eps31, eps32, eps54, d2, d3), the vector the compiled kernels take."""
        return np.array([self.eps, self.eps31, self.eps32, self.eps54, self.d2, self.d3])


class TFControllerSpec(Spec):
    """The TF tracking law of Theorem 1."""

    type: Literal["tf"] = "tf"
    """``tf``: the TF tracking law of Theorem 1."""
    gamma: Annotated[float, Field(gt=0.0, lt=math.pi / 2)] = math.pi / 3
    """gamma*, the angle of R_c with respect to the mid-segment, rad, in (0, pi/2); it also places R_c on the
    MuJoCo model.
    """
    k_g: _Gain = 1.0
    """Gain on z_g, 1/s (0 < k_g <= 1e4)."""
    k_eta: _Gain = 3.0
    """Gain on z_eta, 1/s (0 < k_eta <= 1e4)."""
    variant: Literal["section5", "full"] = "section5"
    """``section5``: eta_r_dot not pre-compensated (the paper's run); ``full``: P_eta and P_g complete."""
    tf: TFSpec = TFSpec()
    """Transverse-function shaping."""

    # The link length is the snake's, not a setting of the law: the scenario gives the plant's
    # (or the one perturbations.model_mismatch makes the controller believe) through believing().
    _link_length: float = PrivateAttr(default=1.0)

    @property
    def link_length(self) -> float:
        """The axle-to-joint distance L the law's kinematics use, m."""
        return self._link_length

    def believing(self, link_length: float, gamma: float | None = None) -> TFControllerSpec:
        """The same law for a snake it believes to have link length L (m) and, if given, gamma*
        (rad)."""
        out = self.model_copy(update={} if gamma is None else {"gamma": float(gamma)})
        out._link_length = float(link_length)
        return out

    def packed(self) -> np.ndarray:
        """(gamma, k_g, k_eta, full, L, eps, eps31, eps32, eps54, d2, d3) for the kernels."""
        full = 1.0 if self.variant == "full" else 0.0
        return np.concatenate([[self.gamma, self.k_g, self.k_eta, full, self._link_length], self.tf.packed()])

    def time_scaled(self, s: float) -> TFControllerSpec:
        """The same law for a scenario slowed down by s: gains divided by s, 1/s."""
        return self.model_copy(update={"k_g": self.k_g / s, "k_eta": self.k_eta / s})


__all__ = ["VARIANTS", "TFControllerSpec", "TFSpec"]
