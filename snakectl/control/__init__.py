"""Controllers: the :class:`~snakectl.control.base.Controller` protocol and its signal layout;
the TF law (:mod:`snakectl.control.tf`); open-loop gaits (:mod:`snakectl.control.undulation`).

Importing this package registers the built-in controllers.
"""

from snakectl.control import tf, undulation  # noqa: F401  (registration)
from snakectl.control.base import (
    CompiledController,
    ContinuousForm,
    Controller,
    ControllerBase,
    Observation,
    Signals,
)

__all__ = ["CompiledController", "ContinuousForm", "Controller", "ControllerBase", "Observation", "Signals"]
