"""The drag kernel against a direct evaluation of its definition (docs/model.md 16).

The oracle takes the parameters as the user gives them (areas, drag coefficient, tether
diameter), the exact altitude |R + rho| - r_earth, the atmosphere model's own density (not the
kernel's fit of it), the air's velocity from omega x r with numpy, and the cross-flow principle
for every string. The kernel's drag is its applied acceleration with the air minus the same
without it (both on one eccentric orbit, so that both go through the same frame code).

With the air turning with the Earth the oracle works in the Earth-centred inertial frame: each
body's inertial position and velocity from the frame (the Keplerian orbit's plane turned by the
inclination about its node, or the J2 reference orbit's frame from its table), the air's velocity
OMEGA_EARTH z x P there, the forces turned back into the frame's axes.
"""
import math

import numpy as np
import pytest

import tetherlib as tl
from tetherlib.core import environment as env
from tetherlib.core import j2 as cj2
from tetherlib.model import atmosphere
from tetherlib.model.declare import OMEGA_EARTH
from tetherlib.model.system import build_system, orbit_elements


def _state(p, D, seed):
    """A bent chain with its crawler half-way along string 7, positions (M, D) and velocities."""
    rng = np.random.default_rng(seed)
    N = p.n_particles
    L = p.length / (N - 1)
    ang = 0.3 * np.cumsum(rng.normal(0.0, 0.4, N - 1))
    d = np.zeros((N - 1, D))
    d[:, 0], d[:, 1] = -np.cos(ang), np.sin(ang)
    if D == 3:
        d[:, 2] = 0.3 * np.sin(np.cumsum(rng.normal(0.0, 0.5, N - 1)))
    d *= L / np.linalg.norm(d, axis=1)[:, None]  # strings of their rest length
    pos = np.zeros((N + 1, D))
    pos[0, 0] = 400.0
    pos[1:N] = pos[0] + np.cumsum(d, axis=0)
    pos[N] = pos[6] + 0.5 * d[6]
    vel = rng.normal(0.0, 0.3, (N + 1, D))
    return pos, vel


def _oracle(p, pos, vel, t, density):
    """Drag forces (N) on every body and their power in the inertial frame (W)."""
    r, rdot, w, _, _ = env.reference_state(t, orbit_elements(p), p.mu)
    D = pos.shape[1]
    P = np.zeros((pos.shape[0], 3))
    V = np.zeros_like(P)
    P[:, :D], V[:, :D] = pos, vel
    u = np.array([rdot, r * w, 0.0]) + V + np.cross([0.0, 0.0, w], P)
    h = np.linalg.norm(P + [r, 0.0, 0.0], axis=1) - p.r_earth
    d = p.drag
    cd = d["drag_coefficient"]
    N = p.n_particles
    F = np.zeros_like(P)
    for i, area in ((0, d["area_mother"]), (N - 1, d["area_sub"]), (N, d["area_crawler"])):
        F[i] = -0.5 * density(h[i]) * cd * area * np.linalg.norm(u[i]) * u[i]
    for j in range(1, N):
        mid, um = 0.5 * (P[j] + P[j - 1]), 0.5 * (u[j] + u[j - 1])
        s = P[j] - P[j - 1]
        e = s / np.linalg.norm(s)
        un = um - np.dot(um, e) * e
        hm = np.linalg.norm(mid + [r, 0.0, 0.0]) - p.r_earth
        f = -0.5 * density(hm) * cd * d["tether_diameter"] * np.linalg.norm(s) * np.linalg.norm(un) * un
        F[j - 1] += 0.5 * f
        F[j] += 0.5 * f
    power = float(np.sum(F[:N] * u[:N])) + float(np.dot(F[N], u[N]))
    # the string's force does work at the mid-point's velocity, which is what the halves give
    return F[:, :D], power


def _kernel(p, p_bare, pos, vel, t):
    sy = build_system(p)
    bare = build_system(p_bare)
    a_air, a_bare = np.zeros_like(pos), np.zeros_like(pos)
    env.applied(t, pos, vel, sy, a_air)
    env.applied(t, pos, vel, bare, a_bare)
    return (a_air - a_bare) * sy.m[:, None], float(sy.env_pw[0])


CASES = {
    "constant": dict(atmosphere="constant", air_density=3e-12),
    "msis": dict(atmosphere="msis", f107=150.0, f107a=150.0, ap=15.0),
    "exponential": dict(atmosphere="exponential"),
}


@pytest.mark.parametrize("D", [2, 3])
@pytest.mark.parametrize("case", list(CASES))
def test_drag_kernel_is_its_definition(case, D):
    p_bare = tl.MAST.with_(n_particles=21, eccentricity=0.01)
    p = p_bare.with_(area_crawler=0.01, **CASES[case])
    pos, vel = _state(p, D, seed=3 + D)
    t = 1234.0  # off perigee: r' != 0
    if case == "constant":
        density, tol = (lambda h: 3e-12), 1e-12
    elif case == "msis":
        density, tol = (lambda h: math.exp(atmosphere.log_density(p, h)[0])), 1e-5  # the fit's 3e-6
    else:
        # the band's fit rounds off the model's kinks at its table's edges (its stated error)
        density, tol = (lambda h: math.exp(atmosphere.log_density(p, h)[0])), 2.0 * atmosphere.fit_band(p).max_error
    F_ref, pw_ref = _oracle(p, pos, vel, t, density)
    F, pw = _kernel(p, p_bare, pos, vel, t)
    scale = np.abs(F_ref).max()
    assert scale > 0.0
    assert np.abs(F - F_ref).max() < tol * scale, (np.abs(F - F_ref).max() / scale, tol)
    assert pw == pytest.approx(pw_ref, rel=tol)
    assert pw < 0.0  # drag never adds energy
    # every string contributes: the line's drag is not lost in the end bodies' (it dominates)
    assert np.abs(F_ref[1:p.n_particles - 1]).max() > 0.0
    assert np.abs(F[1:p.n_particles - 1] - F_ref[1:p.n_particles - 1]).max() < tol * scale


def test_density_series_holds_on_a_long_tether_at_low_altitude():
    """Across many kilometres at 200 km the kernel switches to exp() of the Taylor series: the
    density of a body 10 km below the reference is still the model's to the fit's accuracy."""
    p = tl.MAST.with_(n_particles=3, length=20000.0, altitude=250.0e3, atmosphere="exponential",
                      area_crawler=0.01)
    pos = np.array([[0.0, 0.0], [-10000.0, 0.0], [-20000.0, 0.0], [-5000.0, 0.0]])
    vel = np.zeros_like(pos)
    density = lambda h: math.exp(atmosphere.log_density(p, h)[0])
    F_ref, _ = _oracle(p.with_(eccentricity=0.0), pos, vel, 0.0, density)
    sy = build_system(p)
    a = np.zeros_like(pos)
    env.applied(0.0, pos, vel, sy, a)
    bare = np.zeros_like(pos)
    env.applied(0.0, pos, vel, build_system(p.with_(atmosphere="constant", air_density=0.0)), bare)
    F = (a - bare) * sy.m[:, None]
    rel = np.abs(F - F_ref).max(axis=1) / np.abs(F_ref).max(axis=1)
    assert rel.max() < 2.0 * atmosphere.fit_band(p).max_error + 1e-6, rel


def _frame_eci(p, sy, t):
    """The frame at t in the inertial frame: origin R, V (3,), axes C (3, 3: columns X, Y, Z), omega
    in the frame's axes."""
    if p.j2:
        fr = np.zeros((1, cj2.WS_ROWS, 3))
        cj2.frames(np.array([t]), sy.j2_tab, sy.j2_par, p.mu, fr)
        f = fr[0]
        C = np.column_stack([f[cj2.WS_X], f[cj2.WS_Y], f[cj2.WS_Z]])
        return f[cj2.WS_R].copy(), f[cj2.WS_V].copy(), C, f[cj2.WS_W].copy()
    r, rdot, w, _, nu = env.reference_state(t, orbit_elements(p), p.mu)
    i = math.radians(p.inclination)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(i), -math.sin(i)], [0.0, math.sin(i), math.cos(i)]])
    Rz = np.array([[math.cos(nu), -math.sin(nu), 0.0], [math.sin(nu), math.cos(nu), 0.0], [0.0, 0.0, 1.0]])
    C = Rx @ Rz
    return r * C[:, 0], C @ np.array([rdot, r * w, 0.0]), C, np.array([0.0, 0.0, w])


def _oracle_eci(p, sy, pos, vel, t, density):
    """Drag forces (N, in the frame's axes) on every body and their inertial power (W), the air
    turning with the Earth (or at rest: ``p.corotation`` False).

    :func:`_oracle` in the inertial frame, for every frame the kernel runs in; not a replacement
    for it: differences of inertial velocities of ~7.7 km/s keep ~1e-11 of the drag, against the
    rotating frame's 1e-12 (measured: 7e-12 and 9e-12 with constant air)."""
    R, V, C, w = _frame_eci(p, sy, t)
    D = pos.shape[1]
    rho, v = np.zeros((pos.shape[0], 3)), np.zeros((pos.shape[0], 3))
    rho[:, :D], v[:, :D] = pos, vel
    P = R + rho @ C.T
    Vb = V + (np.cross(w, rho) + v) @ C.T
    wind = np.cross([0.0, 0.0, OMEGA_EARTH if p.corotation else 0.0], P)
    u = Vb - wind
    h = np.linalg.norm(P, axis=1) - p.r_earth
    d = p.drag
    cd = d["drag_coefficient"]
    N = p.n_particles
    F = np.zeros_like(P)
    for i, area in ((0, d["area_mother"]), (N - 1, d["area_sub"]), (N, d["area_crawler"])):
        F[i] = -0.5 * density(h[i]) * cd * area * np.linalg.norm(u[i]) * u[i]
    power = float(np.dot(F[N], Vb[N])) + sum(float(np.dot(F[i], Vb[i])) for i in (0, N - 1))
    for j in range(1, N):
        s = P[j] - P[j - 1]
        e = s / np.linalg.norm(s)
        um = 0.5 * (u[j] + u[j - 1])
        un = um - np.dot(um, e) * e
        hm = np.linalg.norm(0.5 * (P[j] + P[j - 1])) - p.r_earth
        f = -0.5 * density(hm) * cd * d["tether_diameter"] * np.linalg.norm(s) * np.linalg.norm(un) * un
        F[j - 1] += 0.5 * f
        F[j] += 0.5 * f
        power += float(np.dot(f, 0.5 * (Vb[j] + Vb[j - 1])))  # at the mid-point's inertial velocity
    return (F @ C)[:, :D], power


ROTATING = {
    "equator, e = 0.01": dict(eccentricity=0.01, corotation=True),
    # a planar state: the plane's loop with the air turning and with it at rest (``_strings``' ``still``)
    "equator, e = 0.01, planar state": dict(eccentricity=0.01, corotation=True),
    "equator, e = 0.01, at rest, planar state": dict(eccentricity=0.01),
    "51.6 deg, e = 0.01": dict(eccentricity=0.01, inclination=51.6, corotation=True),
    "97 deg, circular": dict(inclination=97.0, corotation=True),
    "51.6 deg, at rest": dict(inclination=51.6),
    "J2 at 51.6 deg": dict(inclination=51.6, j2=True, corotation=True),
    "J2 at 51.6 deg, at rest": dict(inclination=51.6, j2=True),
}


@pytest.mark.parametrize("case", list(ROTATING))
def test_drag_in_air_turning_with_the_earth_is_its_definition(case):
    """Every frame the drag runs in (Keplerian, inclined, J2) against the inertial-frame oracle, with
    the air turning with the Earth and at rest."""
    changes = ROTATING[case]
    # exact gravity: the kernel's power is then the inertial one, the oracle's
    p_bare = tl.MAST.with_(n_particles=21, gravity="exact", **{k: v for k, v in changes.items() if k != "corotation"})
    p = p_bare.with_(area_crawler=0.01, atmosphere="constant", air_density=3e-12, **changes)
    D = 2 if case.endswith("planar state") else 3
    pos, vel = _state(p, D, seed=11)
    t = 1234.0
    sy = build_system(p, dims=D, t_end=2000.0)
    F_ref, pw_ref = _oracle_eci(p, sy, pos, vel, t, lambda h: 3e-12)
    bare = build_system(p_bare, dims=D, t_end=2000.0)
    a_air, a_bare = np.zeros_like(pos), np.zeros_like(pos)
    env.applied(t, pos, vel, sy, a_air)
    env.applied(t, pos, vel, bare, a_bare)
    F, pw = (a_air - a_bare) * sy.m[:, None], float(sy.env_pw[0])
    scale = np.abs(F_ref).max()
    assert np.abs(F - F_ref).max() < 1e-9 * scale, np.abs(F - F_ref).max() / scale
    assert pw == pytest.approx(pw_ref, rel=1e-9)
    if p.corotation and p.inclination > 0.0:
        # the cross-track wind: out of the plane, a force of the order of OMEGA r sin i / v of the drag
        assert np.abs(F[:, 2]).max() > 0.01 * scale


@pytest.mark.parametrize("case", ["msis", "exponential"])
def test_the_kernels_reused_workspace_gives_a_fresh_systems_numbers(case):
    # the drag keeps the density's series of the last reference altitude and leaves a planar
    # state's Z rows alone (``environment.FR_HREF``, ``FR_ZROWS``): one System evaluated at
    # other altitudes (an eccentric orbit, t1 then t2) and on a 3-column state in between must
    # give, at t1 and on the planar state, the numbers of a System that never saw them
    p = tl.MAST.with_(n_particles=21, eccentricity=0.05, area_crawler=0.01, **CASES[case])
    pos2, vel2 = _state(p, 2, seed=11)
    pos3, vel3 = _state(p, 3, seed=12)
    t1, t2 = 300.0, 2000.0  # 300 s after perigee and near apogee: km apart in altitude

    def accel(sy, t, pos, vel):
        out = np.zeros_like(pos)
        env.applied(t, pos, vel, sy, out)
        return out, float(sy.env_pw[0])

    used = build_system(p)
    seen = [accel(used, t, pos, vel) for t, pos, vel in ((t1, pos2, vel2), (t2, pos3, vel3), (t1, pos2, vel2))]
    fresh = [accel(build_system(p), t, pos, vel) for t, pos, vel in ((t1, pos2, vel2), (t2, pos3, vel3))]
    for (a, pw), (a_ref, pw_ref) in zip(seen, fresh + fresh[:1]):
        assert np.array_equal(a, a_ref) and pw == pw_ref
    # and the test can tell: the same state at t2 has another drag than at t1
    assert not np.array_equal(accel(build_system(p), t2, pos2, vel2)[0], fresh[0][0])
