"""The snake as a reinforcement-learning environment: a dm_control task and a Gymnasium env.

- :func:`load` (:mod:`~snakectl.envs.environment`): a MuJoCo scenario's tracking task as a
  ``dm_control.rl.control.Environment``, on a :class:`~snakectl.envs.physics.SnakePhysics` (the
  plant's own model and data, with named accessors) and a
  :class:`~snakectl.envs.task.Tracking` task;
- :mod:`~snakectl.envs.gym`: the same through shimmy, registered as ``snakectl/Tracking-v0``;
- :func:`tf_policy`, :func:`random_policy` (:mod:`~snakectl.envs.policies`): the TF law and a
  random baseline as policies;
- :func:`record_episode` (:mod:`~snakectl.envs.episode`): an episode as a snakectl run folder.
"""

import ctypes.util
import os

# dm_control and MuJoCo pick their OpenGL back end when first imported: on a machine without a
# display (a server, CI) it must be EGL, or rgb_array frames fail (and GLFW warns); only where
# libEGL is there, since MuJoCo's import fails on a back end it cannot load
if not any(
    os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")
) and ctypes.util.find_library("EGL"):
    os.environ["MUJOCO_GL"] = "egl"

from snakectl.envs import gym as _gym
from snakectl.envs.environment import DEFAULT_SCENARIO, load
from snakectl.envs.episode import record_episode
from snakectl.envs.physics import SnakePhysics
from snakectl.envs.policies import random_policy, tf_policy
from snakectl.envs.task import Tracking

_gym.register()

__all__ = [
    "DEFAULT_SCENARIO",
    "SnakePhysics",
    "Tracking",
    "load",
    "random_policy",
    "record_episode",
    "tf_policy",
]
