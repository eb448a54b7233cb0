"""The algorithms of the thesis, array in and array out, with no world in them (GUIDE layer 1).

- :mod:`.som`: the Kohonen self-organizing map (Sect. 3.1), its training phases and schedules,
  with :mod:`.sompak` for SOM_PAK's ``.dat`` and ``.cod`` files;
- :mod:`.msom`: the multiple-SOM classifier (Sect. 3.2), beside the baselines of its comparison
  (:mod:`.baselines`: LVQ1 and backpropagation);
- :mod:`.elman`: the Elman recurrent network and the partition of its state space (Sect. 3.5);
- :mod:`.automata`: finite-state automata, their determinisation and minimisation, and the FSAs
  of a grid (Sect. 3.5);
- :mod:`.qlearning`: Q-learning's rules, schedules and Boltzmann exploration (Sects. 3.4.2-3.4.3);
- :mod:`.metrics`: confusion matrices and rates of classifications.

The names below are the way in (``from replica.learning import SOM``); the modules hold the rest.
"""

from replica.learning.automata import (
    Automaton,
    NFAutomaton,
    cell_fsa,
    from_transitions,
    is_sublanguage,
    minimize,
    topology_fsa,
    transition_table_for_learning,
)
from replica.learning.baselines import LVQ1Classifier, backprop_classifier
from replica.learning.elman import ElmanNetwork
from replica.learning.metrics import confusion_percent, rates
from replica.learning.msom import MultiSOMClassifier
from replica.learning.qlearning import (
    QParams,
    boltzmann_probabilities,
    learning_rate,
    moving_average,
    temperatures,
)
from replica.learning.som import (
    SOM,
    EpochSchedule,
    Phase,
    default_phases,
    lattice_positions,
    read_cod,
)
from replica.learning.sompak import (
    Codebook,
    read_codebook,
    read_dat,
    vcal_hitlists,
    vcal_labels,
    write_cod,
    write_dat,
)

__all__ = ["SOM", "Phase", "EpochSchedule", "default_phases", "lattice_positions",
           "MultiSOMClassifier", "LVQ1Classifier", "backprop_classifier", "ElmanNetwork",
           "Automaton", "NFAutomaton", "minimize", "from_transitions", "cell_fsa", "topology_fsa",
           "is_sublanguage", "transition_table_for_learning", "QParams", "learning_rate",
           "temperatures", "boltzmann_probabilities", "moving_average", "confusion_percent",
           "rates", "read_dat", "write_dat", "read_cod", "read_codebook", "Codebook",
           "write_cod", "vcal_labels", "vcal_hitlists"]
