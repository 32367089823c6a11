"""Settings of the TF tracking law: what a scenario's ``controller: {type: tf, ...}`` holds."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from snakectl.core.spec import PositiveFloat, Spec

#: The law's variants: ``section5`` as in the paper's simulation, ``full`` pre-compensated.
VARIANTS = ("section5", "full")


class TFSpec(Spec):
    """Transverse-function shaping of Section V (dimensionless)."""

    eps: PositiveFloat = 1.0
    """Overall size epsilon of the transverse function (its image shrinks to 0 with eps)."""
    eps31: PositiveFloat = 0.4
    """Amplitude of tau along Z1."""
    eps32: PositiveFloat = 0.8
    """Amplitude of tau along Z2."""
    eps54: PositiveFloat = 0.4
    """Amplitude of nu."""
    d2: PositiveFloat = 2.0
    """Anisotropy of nu (d2 = d3 = 1 gives (33))."""
    d3: PositiveFloat = 1.0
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
    k_g: PositiveFloat = 1.0
    """Gain on z_g, 1/s."""
    k_eta: PositiveFloat = 3.0
    """Gain on z_eta, 1/s."""
    variant: Literal["section5", "full"] = "section5"
    """``section5``: eta_r_dot not pre-compensated (the paper's run); ``full``: P_eta and P_g complete."""
    tf: TFSpec = TFSpec()
    """Transverse-function shaping."""

    def packed(self) -> np.ndarray:
        """(gamma, k_g, k_eta, full, eps, eps31, eps32, eps54, d2, d3) for the kernels."""
        full = 1.0 if self.variant == "full" else 0.0
        return np.concatenate([[self.gamma, self.k_g, self.k_eta, full], self.tf.packed()])

    def time_scaled(self, s: float) -> TFControllerSpec:
        """The same law for a scenario slowed down by s: gains divided by s, 1/s."""
        return self.model_copy(update={"k_g": self.k_g / s, "k_eta": self.k_eta / s})


__all__ = ["VARIANTS", "TFControllerSpec", "TFSpec"]
