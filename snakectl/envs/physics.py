"""The snake's MuJoCo plant as a ``dm_control.mujoco.Physics``, with named accessors.

:class:`SnakePhysics` shares the model and the ``MjData`` of a
:class:`~snakectl.plants.mujoco.plant.MujocoPlant`: dm_control reads and renders the plant's own
state, and a physics step is the plant's (:meth:`MujocoPlant.hold`): the same command filter
(slew limit, joint-angle hold), slip log, tip-over and warning checks as snakectl's own loops,
which is why an environment episode reproduces a native run number for number. A failure of the
plant (tipped over, non-finite, a MuJoCo warning) does not raise out of :meth:`step`: it is kept
in :attr:`failure` and the task ends the episode on it. A SnakePhysics cannot be copied or
pickled: the plant's own state (command filter, unwrapped heading, slip log) lives beside MuJoCo's.
"""

from __future__ import annotations

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper

from snakectl.analysis.slip import slip_series
from snakectl.plants.base import M_G, M_PHI, M_PHI_DOT, STATE_SIZE, PlantError

_NO_COPY = (
    "a SnakePhysics cannot be copied or pickled: the plant's own state (its command filter, the "
    "unwrapped heading, the slip log) lives beside MuJoCo's; build another environment with "
    "snakectl.envs.load instead."
)


class SnakePhysics(dm_mujoco.Physics):
    """dm_control's physics of a MuJoCo snake plant (build it with :meth:`from_plant`).

    Attributes
    ----------
    plant : MujocoPlant
        The plant whose model and data this physics wraps.
    control_dt : float
        The control period, s: the pushes of a perturbed scenario sit on its instants.
    failure : PlantError or None
        Why the plant stopped during the last :meth:`step`, if it did.
    """

    plant = None
    control_dt = 0.0
    failure: PlantError | None = None

    @classmethod
    def from_plant(cls, plant, control_dt: float) -> SnakePhysics:
        """A physics on the plant's own ``MjModel`` and ``MjData`` (no copy).

        Parameters
        ----------
        plant : MujocoPlant
        control_dt : float
            Control period, s.
        """
        physics = cls(wrapper.MjData(plant.data))
        physics.plant = plant
        physics.control_dt = float(control_dt)
        physics._command = np.zeros(2)
        physics._meas = np.empty(STATE_SIZE)
        return physics

    # -- stepping ----------------------------------------------------------------------------
    def reset_snake(self, g0, phi0) -> None:
        """Put the snake at pose g0 (m, m, rad) with shape phi0 (rad) and let it settle on its
        wheels, at rest (:meth:`MujocoPlant.reset`)."""
        self.plant.reset(np.asarray(g0, float), np.asarray(phi0, float))
        self._command[:] = 0.0
        self.failure = None

    def set_command(self, phi_dot_cmd) -> None:
        """The joint-rate command (rad/s, shape (2,)) the next :meth:`step` holds."""
        self._command[:] = phi_dot_cmd

    def step(self, nstep: int = 1) -> None:
        """Hold the command for ``nstep`` physics steps; a plant failure ends up in
        :attr:`failure` (no step is taken after one)."""
        if self.failure is not None:
            return
        try:
            self.plant.hold(self._command, nstep, self.control_dt)
        except PlantError as exc:
            self.failure = exc

    def copy(self, share_model=False):
        raise TypeError(_NO_COPY)

    def __deepcopy__(self, memo):
        raise TypeError(_NO_COPY)

    def __reduce__(self):
        raise TypeError(_NO_COPY)

    # -- named accessors -------------------------------------------------------------------
    def measurement(self) -> np.ndarray:
        """The plant's measurement (g m, m, rad; phi rad; phi_dot rad/s), layout
        :data:`snakectl.plants.base.STATE`; a view reused by the next call."""
        self.plant.observe(self._meas)
        return self._meas

    def pose(self) -> np.ndarray:
        """The pose of R_c, (x m, y m, theta rad), theta continuous (not wrapped)."""
        return self.measurement()[M_G : M_G + 3].copy()

    def phi(self) -> np.ndarray:
        """The joint angles phi_1, phi_2, rad."""
        return self.measurement()[M_PHI : M_PHI + 2].copy()

    def phi_dot(self) -> np.ndarray:
        """The joint rates, rad/s."""
        return self.measurement()[M_PHI_DOT : M_PHI_DOT + 2].copy()

    def command_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The joint servos' command filter: the command applied after the slew limit (2, rad/s)
        and the joint angles the hold pulls towards (2, rad)
        (:meth:`~snakectl.plants.mujoco.plant.MujocoPlant.command_state`)."""
        return self.plant.command_state()

    def segment_poses(self) -> dict[str, np.ndarray]:
        """Per segment (tail, mid, head), the planar pose of its body frame (x m, y m, yaw rad,
        in (-pi, pi]), from the current qpos (``mj_kinematics``; the next step recomputes it)."""
        mujoco.mj_kinematics(self.model.ptr, self.data.ptr)
        out = {}
        index = self.plant.index
        for seg, body in zip(index.segments, index.segment_body, strict=True):
            x, y = self.data.xpos[body][:2]
            r = self.data.xmat[body]
            out[seg] = np.array([x, y, np.arctan2(r[3], r[0])])
        return out

    def wheel_contacts(self) -> dict[str, dict]:
        """Per wheel (named as the plant names them, ``plant.geometry.wheels``): ``normal_n`` (its load, N),
        ``friction_use`` (|F_t| / (mu F_n), 1 on the friction cone, NaN without contact),
        ``force_n`` (3, N, world axes: the force of the floor on the wheel, zero without contact),
        ``lateral_slip_m_s`` and ``rolling_slip_m_s`` (velocity of the contact point across and
        along the wheel, m/s), as the slip log reads them (MuJoCo evaluates sensors at the start
        of the last physics step)."""
        plant = self.plant
        wheels = plant.geometry.wheels
        row = plant.snapshot_row()[None, :]
        s = slip_series(
            row,
            plant.layout,
            plant.spec.wheel_radius,
            plant.wheel_friction,
            wheels=wheels,
            segments=plant.geometry.segments,
        )
        return {
            w: {
                "normal_n": float(s["normal"][0, j]),
                "force_n": s["force"][0, j].copy(),
                "friction_use": float(s["friction_use"][0, j]),
                "lateral_slip_m_s": float(s["lateral"][0, j]),
                "rolling_slip_m_s": float(s["rolling"][0, j]),
            }
            for j, w in enumerate(wheels)
        }


__all__ = ["SnakePhysics"]
