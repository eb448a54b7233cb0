"""The worlds the algorithms act in (GUIDE layer 2): each a model of one task of the thesis.

- :mod:`.gridworld`: the grid world of chapter 3 and its sensor mappings (Sect. 3.5), with
  :mod:`.gridworld_design` (how the mappings were designed) and :mod:`.grid_learning` (Q-learning
  in it, with the state trackers);
- :mod:`.peg2d`: the 2-D peg's contact states and their forces (Sects. 4.1-4.3);
- :mod:`.fms`: the simulated tool insertions of the flexible manufacturing system (Sect. 4.4);
- :mod:`.qualitative`: the qualitative contact model, its state graph, its simulated sensor and
  its plan executor (Sect. 4.5);
- :mod:`.zebra`: the simulated Zebra ZERO cell of chapter 5 and its gymnasium environment.

The names below are the way in (``from replica.tasks import PegHole, PegInHoleEnv``). The cell's
names (those of :mod:`.zebra` and :mod:`.fms`) load MuJoCo, so they are imported when first used.
"""

import importlib

from replica.tasks.grid_learning import TrialResult, greedy_steps, run_trials
from replica.tasks.gridworld import SensorMapping, load_mappings
from replica.tasks.peg2d import PegHole
from replica.tasks.qualitative import Pose, QualitativeTask, state_graph

#: the names of the MuJoCo modules, imported when first used: name -> module
_LAZY = {**dict.fromkeys(("PegInHoleEnv", "Scene", "Cell", "ControlParams", "ForceSensor",
                          "SignalProcessor", "PEGS"), "replica.tasks.zebra"),
         **dict.fromkeys(("ToolInsertionCell", "Tool", "Clamp"), "replica.tasks.fms")}

__all__ = ["SensorMapping", "load_mappings", "run_trials", "greedy_steps", "TrialResult",
           "PegHole", "QualitativeTask", "Pose", "state_graph", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
