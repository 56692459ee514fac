"""Analysis of cortical maps (numpy arrays only).

Pinwheels (:mod:`.pinwheels`), column spacing (:mod:`.spacing`), iso-
orientation lines / OD borders / crossing angles (:mod:`.contours`), linear
zones / fractures / saddle points (:mod:`.zones`), selectivity, retinotopy,
everything at once (:func:`analyse_map`) and comparison with published
measurements (:func:`compare_with_biology`).
"""

from cortexsim.analysis.biology import REFERENCES, compare_with_biology
from cortexsim.analysis.contours import (
    crossing_angle_histogram, crossing_angles, distance_to_od_border, iso_orientation_contours, od_borders,
    pinwheel_od_position,
)
from cortexsim.analysis.overlays import MapOverlays, map_overlays
from cortexsim.analysis.peak_fit_spacing import peak_fit_density, peak_fit_spacing
from cortexsim.analysis.fields import as_field, maps_from_weights, orientation, retinotopy_from_weights
from cortexsim.analysis.pinwheels import (
    find_pinwheels, match_points, pinwheel_density, pinwheels_by_contours, pinwheels_by_winding,
)
from cortexsim.analysis.retinotopy import retinotopy_regularity
from cortexsim.analysis.selectivity import selectivity_map
from cortexsim.analysis.spacing import (
    column_spacing, local_column_spacing, od_spacing, peak_wavelength, power_spectrum, radial_spectrum,
)
from cortexsim.analysis.stats import analyse_map, scalar_stats
from cortexsim.analysis.zones import orientation_critical_points, zone_masks, zone_statistics

__all__ = [
    "as_field", "orientation", "maps_from_weights", "retinotopy_from_weights",
    "find_pinwheels", "pinwheels_by_contours", "pinwheels_by_winding", "pinwheel_density", "match_points",
    "column_spacing", "od_spacing", "peak_wavelength", "local_column_spacing", "power_spectrum", "radial_spectrum",
    "peak_fit_spacing", "peak_fit_density",
    "iso_orientation_contours", "od_borders", "crossing_angles", "crossing_angle_histogram",
    "distance_to_od_border", "pinwheel_od_position",
    "zone_masks", "zone_statistics", "orientation_critical_points",
    "selectivity_map", "retinotopy_regularity",
    "map_overlays", "MapOverlays",
    "analyse_map", "scalar_stats", "compare_with_biology", "REFERENCES",
]
