"""Drawing of cortical maps (matplotlib, Agg backend; nothing here needs a display)."""

import os

import matplotlib

# The simulator runs headless (CI, remote machines): use Agg unless the user
# chose a backend explicitly through MPLBACKEND.
if "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")

from cortexsim.viz.colour import colour_circle, orientation_rgb  # noqa: E402
from cortexsim.viz.maps import plot_fig4, plot_iso_orientation, plot_orientation_ocularity  # noqa: E402
from cortexsim.viz.statistics import plot_gcal_statistics, plot_statistics  # noqa: E402

__all__ = ["orientation_rgb", "colour_circle", "plot_orientation_ocularity", "plot_iso_orientation", "plot_fig4", "plot_statistics",
           "plot_gcal_statistics"]
