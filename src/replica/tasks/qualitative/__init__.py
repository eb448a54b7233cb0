"""The qualitative contact model of a 2-D peg and hole (thesis Sect. 4.5): its constraints,
regions and contact states (:mod:`.model`, Sects. 4.5.1-4.5.2, Table 4.13, Eq. 4.4), the motions
and the state graph they make (:mod:`.graph`, Sect. 4.5.3, Fig. 4.34), the simulated force
sensor with its SOM of perception states (:mod:`.sensor`, Sect. 4.5.4, Tables 4.14-4.15) and
the plan executor (:mod:`.plan`, Sects. 4.5.3-4.5.4, Figs. 4.36 and 4.39).

The model's and the graph's names are re-exported here (``from replica.tasks.qualitative import
QualitativeTask, state_graph``); the sensor and the plan are their own modules. The figures of
Sect. 4.5 are :mod:`replica.experiments.ch4_qualitative`.
"""

from replica.tasks.qualitative.graph import (
    Motion,
    Transition,
    default_alphas,
    first_transition,
    motions,
    sample_poses,
    state_graph,
)
from replica.tasks.qualitative.model import (
    CONSTRAINTS,
    CONTACTS,
    CORNERS,
    DEFAULT_TASK,
    INITIAL_REGIONS,
    KEEPABLE,
    PRINTED_ALPHA_ROW,
    PRINTED_TABLE_4_13,
    REGION_CONSTRAINTS,
    REGIONS,
    SECT_4_5_3_SEQUENCE,
    TABLE_4_14,
    TOL,
    VARIABLES,
    Pose,
    QualitativeTask,
    backstep_margin,
    check_backstep,
    constraints,
    contact_pose,
    contacts,
    corners,
    derivative_signs,
    derivatives,
    is_allowed,
    is_free,
    max_backstep,
    parse_state,
    penetration_depth,
    region,
    region_membership,
    state,
    state_name,
    table_4_13,
    table_4_13_disagreements,
)

__all__ = ["CONSTRAINTS", "CONTACTS", "REGIONS", "INITIAL_REGIONS", "VARIABLES", "CORNERS", "TOL",
           "REGION_CONSTRAINTS", "TABLE_4_14", "SECT_4_5_3_SEQUENCE", "PRINTED_TABLE_4_13",
           "PRINTED_ALPHA_ROW", "KEEPABLE", "QualitativeTask", "Pose", "DEFAULT_TASK", "corners",
           "constraints", "is_allowed", "is_free", "penetration_depth", "region",
           "region_membership", "contacts", "state", "state_name", "parse_state", "contact_pose",
           "derivatives", "derivative_signs", "table_4_13", "table_4_13_disagreements",
           "max_backstep", "check_backstep", "backstep_margin", "Motion", "Transition", "motions",
           "first_transition", "sample_poses", "default_alphas", "state_graph"]
