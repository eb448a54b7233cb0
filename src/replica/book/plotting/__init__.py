"""Plots of the book: one function per kind of thesis figure, returning a matplotlib Figure.

The SOM maps and the panels of chapters 3-4 are :mod:`.maps`; the plots of the simulated cell
(chapter 5 and the beyond-the-thesis chapter) are :mod:`.cell`. Both are re-exported here:
``from replica.book import plotting; plotting.som_grid(ax, som)``.
"""

from replica.book.plotting.cell import (
    TORQUE_PLANES,
    calibration_history,
    capture_sensitivity,
    condition_curves,
    information_bars,
    insertion_times,
    mechanism_scatter,
    policy_map,
    seed_curves,
    som_in_torque_space,
    success_blocks,
    success_vs_time,
    torque_map,
    voronoi_slice,
)
from replica.book.plotting.maps import (
    CITED_TABLE_3_1,
    CLASS_COLOURS,
    activation_panels,
    activation_snapshots,
    activation_trajectories,
    activation_trajectory,
    class_densities_1d,
    data_and_maps_2d,
    insertion_signals,
    learning_curves,
    map_partition,
    map_values,
    region_map,
    sensor_mapping,
    som_grid,
    table_3_1_errors,
    table_figure,
    thesis_vs_replica,
    umatrix_labels,
)

__all__ = ["som_grid", "class_densities_1d", "data_and_maps_2d", "thesis_vs_replica",
           "table_3_1_errors", "sensor_mapping", "learning_curves", "map_values", "region_map",
           "umatrix_labels", "table_figure", "activation_panels", "insertion_signals",
           "activation_trajectory", "activation_trajectories", "map_partition",
           "activation_snapshots", "CLASS_COLOURS", "CITED_TABLE_3_1", "som_in_torque_space",
           "voronoi_slice", "insertion_times", "success_blocks", "success_vs_time", "policy_map",
           "capture_sensitivity", "torque_map", "information_bars", "seed_curves",
           "condition_curves", "calibration_history", "mechanism_scatter", "TORQUE_PLANES"]
