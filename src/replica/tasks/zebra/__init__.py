"""The simulated robot cell of thesis chapter 5: a Zebra ZERO arm with a wrist force/torque
sensor over a resin platform with three chamferless holes, in MuJoCo.

- :mod:`~replica.tasks.zebra.scene`: the MJCF model and the holes (:class:`Scene`, :data:`PEGS`);
- :mod:`~replica.tasks.zebra.kinematics`: forward kinematics, Jacobian, inverse kinematics;
- :mod:`~replica.tasks.zebra.sensor`: sensor model, Butterworth filter (Eq. 5.1), weight
  compensation;
- :mod:`~replica.tasks.zebra.cell`: the 140 Hz controller and the task primitives;
- :mod:`~replica.tasks.zebra.env`: a gymnasium environment over those primitives (``import replica``
  registers it for ``gymnasium.make``);
- :mod:`~replica.tasks.zebra.variants`: named cells (the identified one, the model's defaults,
  and the rigid grasp chapter 5 ran before it);
- :mod:`~replica.tasks.zebra.render`: offscreen pictures of the cell.

Offscreen rendering needs an OpenGL backend: without a display, ``MUJOCO_GL`` defaults to
``egl`` here (set it yourself, before the first import of mujoco, to choose another).
"""

import os

if "DISPLAY" not in os.environ and "WAYLAND_DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

from replica.tasks.zebra.cell import (  # noqa: E402
    Cell,
    ControlParams,
    MoveResult,
    SenseResult,
    SimulationUnstable,
)
from replica.tasks.zebra.env import DIRECTIONS_DEG, PegInHoleEnv  # noqa: E402
from replica.tasks.zebra.kinematics import Chain, chain_from_model  # noqa: E402
from replica.tasks.zebra.scene import PEGS, PegSpec, Scene, build_model  # noqa: E402
from replica.tasks.zebra.sensor import EQ_5_1, KGF, ForceSensor, SignalProcessor, butterworth  # noqa: E402
from replica.tasks.zebra.variants import CELL_VARIANTS, cell_variant  # noqa: E402

__all__ = ["Cell", "ControlParams", "MoveResult", "SenseResult", "SimulationUnstable",
           "PegInHoleEnv", "DIRECTIONS_DEG", "Chain", "chain_from_model", "PEGS", "PegSpec",
           "Scene", "build_model", "EQ_5_1", "KGF", "ForceSensor", "SignalProcessor",
           "butterworth", "CELL_VARIANTS", "cell_variant"]
