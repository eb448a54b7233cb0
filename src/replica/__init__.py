"""replica: a reproducible replication of Cervera (1997), *Perception-Based Learning for Fine
Motion Planning in Robot Manipulation*.

Subpackages follow the thesis: :mod:`replica.som` (Sect. 3.1), :mod:`replica.msom` (Sect. 3.2),
:mod:`replica.datasets` (the benchmark problems of Sect. 3.2.3-3.2.4), :mod:`replica.sompak`
(SOM_PAK file formats), :mod:`replica.figures` and :mod:`replica.claims` (the book pipeline and
the claims ledger), :mod:`replica.experiments` (one function per thesis table or figure),
:mod:`replica.zebra` (the simulated cell of chapter 5, with a gymnasium environment).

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
            # the entry point is a string: gymnasium imports replica.zebra at make time;
            # no max_episode_steps, the environment truncates by simulated time itself
            gymnasium.register(env_id, entry_point="replica.zebra.env:PegInHoleEnv",
                               kwargs={"peg": peg, "timeout": timeout})


_register_gym_ids()
