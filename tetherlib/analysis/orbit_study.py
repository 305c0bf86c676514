"""Studies of the orbit as it is (notebook 16), by topic: one name space for the notebook.

The paper's assumption 2 (a circular orbit, no force but the Earth's gravity) lifted in the two
ways issue 17 built (``docs/model.md`` 16): an eccentric reference orbit and drag in an
atmosphere at rest.

- ``orbit_libration``: libration forced by eccentricity;
- ``drag_tilt``: the tether's tilt under drag, straight (closed form) and flexible (runs);
- ``drag_crawler``: the paper's runs with and without drag, the neutral point;
- ``orbit_decay``: the orbit's decay against the textbook rate.
"""
from .drag_crawler import (  # noqa: F401
    drag_work_at, crawler_table, heading_after, neutral_point, string_angles, kink_at_crawler,
    CRAWLER_DTYPE,
)
from .drag_tilt import (  # noqa: F401
    density_at, Tilt, drag_tilt_line, tension_scale, local_pitch, local_frame, principal_tilt,
    libration_period, tilt_run, mean_over, chord_deflection, msis, closed_form_curve, tilt_table,
    TILT_DTYPE,
)
from .orbit_decay import (  # noqa: F401
    com_semi_major_axis, ballistic_coefficient, Decay, decay,
)
from .orbit_libration import (  # noqa: F401
    SQRT3, dumbbell, Libration, eccentric_libration, libration_components,
)
