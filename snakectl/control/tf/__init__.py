"""The Transverse Function controller of Morin and Samson.

:mod:`~snakectl.control.tf.transverse`: the transverse function of Theorem 2 with the shaping
of Section V; :mod:`~snakectl.control.tf.law`: the law of Theorem 1, (23)-(25), and alpha(0);
:mod:`~snakectl.control.tf.certificate`: conditions 1 and 2 of Theorem 1 on a dense sample;
:mod:`~snakectl.control.tf.continuous`: the closed loop as one ODE;
:mod:`~snakectl.control.tf.controller`: the :class:`~snakectl.control.base.Controller`.
"""

from snakectl.control.tf.controller import TFController
from snakectl.control.tf.spec import TFControllerSpec, TFSpec
from snakectl.core.registry import register

register(
    "controller",
    "tf",
    TFControllerSpec,
    TFController,
    summary="the TF tracking law of Theorem 1 (Section V shaping)",
)

__all__ = ["TFController", "TFControllerSpec", "TFSpec"]
