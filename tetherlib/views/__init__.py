"""What a reader sees: figures and interactive explorers, in one style.

``import tetherlib.views as tv`` gives everything a notebook calls:

- style and saving: :data:`BODY_COLORS`, :func:`save_figure` (:mod:`.style`);
- the paper's figures: :func:`stroboscopic`, :func:`trajectories`, :func:`compare_trajectories`,
  :func:`arc_length`, :func:`overview` (:mod:`.paper_figures`), :func:`write_animation`;
- the studies' figures: ``plot_*`` (:mod:`.study_figures`);
- the elastic tether's figures (:mod:`.elastic_figures`) and explorer :func:`elastic_explorer`;
- the driven crawler's figures (:mod:`.climber_figures`) and explorer :func:`climber_explorer`;
- the late phase's figures and explorer (:mod:`.late_phase_figures`, :mod:`.late_phase_widgets`): :func:`plot_arrival_cdfs`,
  :func:`plot_quantiles_vs`, :func:`late_phase_explorer`;
- the orbit and the air's figures (:mod:`.orbit_figures`) and explorer :func:`orbit_explorer`;
- explorers: :func:`s0_n_explorer`, :func:`full_explorer`, :func:`study_explorer`
  (:mod:`.widgets`), built on :class:`Explorer` (:mod:`.explorer`);
- :func:`about` for a notebook's About cell;
- the interactive 3D view and the out-of-plane explorer (:mod:`.view3d`): ``tv.out_of_plane_explorer()``,
  ``tv.tether_figure_3d(result)``, ``tv.show_frame``, imported on first use so that plotly loads only
  where they are used.
"""
from .about import about, versions
from .elastic_figures import (plot_divergence, plot_energy_budget, plot_rigid_limit, plot_slack_map,
                              plot_times_vs_EA)
from .climber_widgets import climber_explorer
from .elastic_widgets import elastic_explorer
from .animation import write_animation
from .explorer import HINT, RUNS, Explorer, hint_only
from .late_phase_figures import plot_arrival_cdfs, plot_quantiles_vs
from .late_phase_widgets import late_phase_explorer
from .orbit_widgets import orbit_explorer
from .frames import snapshot_indices, time_marks, x_stretch
from .paper_figures import arc_length, compare_trajectories, overview, stroboscopic, trajectories
from .study_figures import (plot_convergence, plot_crossing_maps, plot_escape, plot_invariant_drifts,
                            plot_libration, plot_tension_map, plot_tolerance, plot_trajectories,
                            plot_transit_sweep)
from .style import BODIES, BODY_COLORS, RUN_COLORS, save_figure
from .widgets import PLOTS, VIEWS, full_explorer, s0_n_explorer, study_explorer

__all__ = ["about", "versions", "write_animation", "HINT", "RUNS", "Explorer", "hint_only",
           "snapshot_indices", "time_marks", "x_stretch", "arc_length", "compare_trajectories", "overview",
           "stroboscopic", "trajectories", "plot_convergence", "plot_crossing_maps", "plot_escape",
           "plot_invariant_drifts", "plot_libration", "plot_tension_map", "plot_tolerance",
           "plot_trajectories", "plot_transit_sweep", "BODIES", "BODY_COLORS", "RUN_COLORS",
           "save_figure", "PLOTS", "VIEWS", "full_explorer", "s0_n_explorer", "study_explorer",
           "plot_divergence", "plot_energy_budget", "plot_rigid_limit", "plot_slack_map", "plot_times_vs_EA",
           "elastic_explorer", "climber_explorer", "late_phase_explorer", "orbit_explorer", "plot_arrival_cdfs", "plot_quantiles_vs"]

#: names of :mod:`.view3d`, imported on first use (module ``__getattr__``, PEP 562)
_LAZY_3D = ("out_of_plane_explorer", "tether_figure_3d", "show_frame")
__all__ += list(_LAZY_3D)


def __getattr__(name: str):
    if name in _LAZY_3D:
        from . import view3d
        return getattr(view3d, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
