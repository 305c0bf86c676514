"""A crawler captured at a joint: it moves with the joint's particle until the motion lets it go.

Where the crawler cannot pass a joint (the crossing map leaves it no speed past it, it would
re-cross the joint at once, or it rattles back and forth across it: caught in a fold), it is
captured there: a plastic impact with particle J (its velocity relative to J goes to zero, the
tether taking the impulse with its own mobility, as in a crossing), after which crawler and
particle move as one body of mass m_J + m_c (``sys.minv[J]`` merged; ``sys.capture[0]`` = J; the
crawler's row copies particle J's, ``tetherlib.core.dynamics``). The kinetic energy the impact
takes is returned for the run's loss ledger.

It is let go where, placed on one of the two strings at J and free to slide, it would move away
from J: ``slide`` is its acceleration relative to particle J along string J+1 (forward) or, with
the sign turned, along string J (back), from the constrained solve of the crawler on that
string with its velocity relative to J zero. Both <= 0 is a valley (the fold holds it); the
first to turn positive, located on the integrator's dense output, lets it go that way.
"""
from __future__ import annotations

import math

import numpy as np

from .crossing import solve_contact, contact_matrix
from .geometry import diff3
from .dynamics import rhs
from .elastic import string_tension3
from .jit import allocating_kernel, kernel
from .rigid import project_velocities
from .slack import kinetic
from .system import TETHER_ELASTIC

#: ``Segment`` status: a captured crawler goes onto string J+1 / back onto string J
FREE_FORWARD = 3
FREE_BACKWARD = 4


@allocating_kernel
def merge(pos, vel, J, sys):
    """Capture the crawler (at particle J) in place: the plastic impact that brings its velocity
    relative to J to zero, then crawler and particle as one body. Returns the kinetic energy the
    impact took, J."""
    N = pos.shape[0] - 1
    D = pos.shape[1]
    ke0 = kinetic(vel, sys.m)
    K, Ki = contact_matrix(pos, J, sys)
    u = np.empty(D)
    for c in range(D):
        u[c] = vel[N, c] - vel[J, c]
    # P = K^-1 (0 - u): the internal impulse on the crawler (-P on particle J)
    P = np.empty(D)
    solve_contact(K, Ki, u, P)
    for c in range(D):
        vel[N, c] += sys.minv[N] * -P[c]
        vel[J, c] -= sys.minv[J] * -P[c]
    if sys.tether != TETHER_ELASTIC:
        # the crawler is on the joint to the event's precision (~1e-12 m): the chain's
        # constraints keep particle J where it is
        for c in range(D):
            pos[N, c] = pos[J, c]
        project_velocities(pos, vel, 0, sys)  # -P through the taut strings, as in a crossing
    else:
        # on a Verlet step's resolution the crawler may be microns from the joint: both go to
        # their centre of mass, which keeps momentum and angular momentum exactly (their velocities
        # are equal now) and the energy to second order; moving the crawler alone onto J would
        # book m g . delta of orbital energy per capture (4e-5 J for 5 um)
        w = sys.m[J] / (sys.m[J] + sys.m[N])
        for c in range(D):
            pos[J, c] = w * pos[J, c] + (1.0 - w) * pos[N, c]
            pos[N, c] = pos[J, c]
    sys.minv[J] = 1.0 / (sys.m[J] + sys.m[N])
    sys.capture[0] = J
    for c in range(D):  # equal to round-off already: now exactly, as the rows are one body's
        vel[N, c] = vel[J, c]
    return ke0 - kinetic(vel, sys.m)


@kernel
def unmerge(sys):
    """Let the captured crawler go: particle J's own mass again; returns J."""
    J = sys.capture[0]
    sys.minv[J] = 1.0 / sys.m[J]
    sys.capture[0] = -1
    return J


@kernel
def slide(t, Y, sys, forward, F):
    """The captured crawler's acceleration relative to particle J along string J+1 (forward) or
    toward J-1 along string J (back), m/s^2, were it free to slide there: > 0 lets it go that
    way. ``F`` is scratch of Y's shape; ``sys`` is left as it was."""
    M = sys.minv.shape[0]
    N = M - 1
    J = sys.capture[0]
    k = J + 1 if forward else J
    merged = sys.minv[J]
    sys.minv[J] = 1.0 / sys.m[J]
    sys.capture[0] = -1
    rhs(t, Y, F, k, sys)
    sys.minv[J] = merged
    sys.capture[0] = J
    ex, ey, ez = diff3(Y, k, k - 1)
    ax, ay, az = diff3(F, M + N, M + J)
    g = (ax * ex + ay * ey + az * ez) / math.sqrt(ex * ex + ey * ey + ez * ez)
    return g if forward else -g


@kernel
def free_measure(t, Y, sys, F):
    """(largest slide measure, its direction: FREE_FORWARD or FREE_BACKWARD); > 0 lets it go.
    A joint next to an end body offers only the string away from it."""
    N = sys.minv.shape[0] - 1
    J = sys.capture[0]
    gf = slide(t, Y, sys, True, F) if J + 1 <= N - 1 else -np.inf
    gb = slide(t, Y, sys, False, F) if J >= 1 else -np.inf
    if gf >= gb:
        return gf, FREE_FORWARD
    return gb, FREE_BACKWARD


@kernel
def elastic_free_measure(pos, vel, sys):
    """:func:`free_measure` of the elastic tether in closed form, from the positions (M, D), m,
    and velocities (M, D), m/s (D = 2 or 3 columns), of one frame (the Hill frame or the Verlet
    step's non-rotating one: only distances and their rates enter).

    On the elastic tether the crawler feels no string, only gravity and its chord constraint;
    placed at particle J with its velocity, it has J's gravity and inertial accelerations, and the
    constraint's forces on the crawler and on J are normal to the chord (psi's gradients there are
    perp(d) and perp(d) or 0). Its acceleration relative to J along a string is therefore minus
    J's string-force acceleration along it: with F_J = T_{J+1} e_{J+1} - T_J e_J (e_j the unit
    chord of string j, from particle j-1 to j; N),

        forward = -F_J . e_{J+1} / m_J,    back = F_J . e_J / m_J    (m/s^2),

    what :func:`slide`'s two right-hand sides give (to round-off: ``test_capture``), at O(1)
    cost instead of two O(N) right-hand sides and a change of frame per step of a capture; the
    Verlet loop uses it. Where both strings at J are slack it is exactly 0 (the crawler stays with
    J), where :func:`slide`'s round-off of either sign let it go and captured it again at once:
    hundreds of spurious captures per late phase, and an energy balance of 3.7e-6 instead of 2e-7
    (``docs/model.md`` 11.5).
    Returns (largest measure, FREE_FORWARD or FREE_BACKWARD); > 0 lets it go.
    """
    N = sys.minv.shape[0] - 1
    J = sys.capture[0]
    fx = fy = fz = 0.0
    ebx = eby = ebz = efx = efy = efz = 0.0
    if J >= 1:  # string J: particle J-1 to J
        dx, dy, dz = diff3(pos, J, J - 1)
        dvx, dvy, dvz = diff3(vel, J, J - 1)
        T, _, ln, _ = string_tension3(dx, dy, dz, dvx, dvy, dvz, sys.k_axial, sys.Lc, sys.c_damp[J - 1])
        ebx, eby, ebz = dx / ln, dy / ln, dz / ln
        fx -= T * ebx
        fy -= T * eby
        fz -= T * ebz
    if J + 1 <= N - 1:  # string J+1: particle J to J+1
        dx, dy, dz = diff3(pos, J + 1, J)
        dvx, dvy, dvz = diff3(vel, J + 1, J)
        T, _, ln, _ = string_tension3(dx, dy, dz, dvx, dvy, dvz, sys.k_axial, sys.Lc, sys.c_damp[J])
        efx, efy, efz = dx / ln, dy / ln, dz / ln
        fx += T * efx
        fy += T * efy
        fz += T * efz
    m_J = sys.m[J]
    gf = -(fx * efx + fy * efy + fz * efz) / m_J if J + 1 <= N - 1 else -np.inf
    gb = (fx * ebx + fy * eby + fz * ebz) / m_J if J >= 1 else -np.inf
    if gf >= gb:
        return gf, FREE_FORWARD
    return gb, FREE_BACKWARD
