"""replica: a reproducible replication of Cervera (1997), *Perception-Based Learning for Fine
Motion Planning in Robot Manipulation*.

The package is five layers, each importing only from the ones above it in this list:

- :mod:`replica.learning`: the algorithms (the SOM, MSOM, the baselines, the Elman network,
  automata, Q-learning's rules), with :mod:`replica.datasets` (the benchmark problems of
  Sects. 3.2.3-3.2.4);
- :mod:`replica.tasks`: the worlds (the grid world, the 2-D peg, the FMS insertions, the
  qualitative model, the simulated Zebra ZERO cell with its gymnasium environment);
- :mod:`replica.agent`: the architecture of chapter 5, which joins the two;
- :mod:`replica.experiments`: one function per thesis table or figure;
- :mod:`replica.book`: the book's machinery (figures, plots, the claims ledger, the runs of the
  notebooks and the site).

Importing the package registers that environment with gymnasium, one id per peg with the
thesis's timeout (``gymnasium.make("replica/ZebraPegInHole-square-v0", seed=0)``); the cell's
modules (and MuJoCo) load only when an environment is made.
"""

__version__ = "0.1.0"

#: the gymnasium ids of the chapter 5 cell: peg -> (id, timeout in s of the thesis's trials:
#: 20 s for the cylinder's learning, 30 s for the square's and the triangle's)
GYM_IDS = {"cylinder": ("replica/ZebraPegInHole-cylinder-v0", 20.0),
           "square": ("replica/ZebraPegInHole-square-v0", 30.0),
           "triangle": ("replica/ZebraPegInHole-triangle-v0", 30.0)}


def _register_gym_ids() -> None:
    import gymnasium

    for peg, (env_id, timeout) in GYM_IDS.items():
        if env_id not in gymnasium.registry:
            # the entry point is a string: gymnasium imports replica.tasks.zebra at make time;
            # no max_episode_steps, the environment truncates by simulated time itself
            gymnasium.register(env_id, entry_point="replica.tasks.zebra.env:PegInHoleEnv",
                               kwargs={"peg": peg, "timeout": timeout})


_register_gym_ids()
