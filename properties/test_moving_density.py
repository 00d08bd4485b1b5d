"""Time-varying densities (issue 26): ``d phi / dt`` and the cells' ``dC/dt`` against central
differences in time, on random moving mixtures and cells; a static density changes nothing."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from coverage_ctrl import Region, tessellate
from coverage_ctrl.geometry.moving import MovingFunctionDensity, MovingGaussianMixture, centroid_rate
from coverage_ctrl.verification import strategies as S

#: the central-difference step, as a share of the mixture's time scale (its narrowest width over its
#: speed scale), and the agreement asked, relative to that speed scale: truncation (1e-3)^2, rounding
#: of the rtol = 1e-13 quadrature 1e-13 / 1e-3
H_SHARE = 1e-3
RTOL = 1e-5


@st.composite
def moving_mixtures(draw: st.DrawFn, region: Region) -> MovingGaussianMixture:
    k = draw(st.integers(1, 3))
    D = region.diameter
    lo, hi = region.vertices.min(0), region.vertices.max(0)
    means = np.array([[draw(st.floats(lo[0], hi[0])), draw(st.floats(lo[1], hi[1]))] for _ in range(k)])
    sig = np.array([draw(st.floats(0.05, 0.5)) * D for _ in range(k)])
    rho = [draw(st.floats(-0.8, 0.8)) for _ in range(k)]
    ratio = [draw(st.floats(0.3, 1.0)) for _ in range(k)]
    covs = np.array([[[s * s, r * s * s * a], [r * s * s * a, (s * a) ** 2]] for s, r, a in zip(sig, rho, ratio, strict=True)])
    unit = st.floats(-1, 1)
    return MovingGaussianMixture(
        means, covs, [draw(st.floats(0.1, 2.0)) for _ in range(k)],
        velocities=[[draw(unit) * D, draw(unit) * D] for _ in range(k)],
        radii=[draw(st.floats(0, 0.3)) * D for _ in range(k)],
        angular_rates=[draw(st.floats(-3, 3)) for _ in range(k)],
        phases=[draw(st.floats(0, 6.3)) for _ in range(k)],
        growth=[draw(st.floats(-0.5, 0.5)) for _ in range(k)],
        base=draw(st.floats(1e-3, 0.1)) / region.area, rtol=1e-13)


def _speed(g: MovingGaussianMixture, t: float, D: float) -> float:
    return float(np.abs(g.mean_rate(t)).max() + D * np.abs(g.growth / (1 + g.growth * t)).max()) + 1e-3 * D


def _step(g: MovingGaussianMixture, t: float, D: float) -> float:
    width = float(np.sqrt(np.linalg.eigvalsh(g.at(t).covs)[:, 0]).min())
    return H_SHARE * width / _speed(g, t, D)


@settings(max_examples=60)
@given(S.convex_regions(), st.data())
def test_the_density_rate_is_the_time_derivative_of_the_density(region, data):
    g = data.draw(moving_mixtures(region))
    t = data.draw(st.floats(0.0, 0.5))
    q = data.draw(S.agent_configurations(region, max_agents=8))
    H = _step(g, t, region.diameter)
    fd = (g.at(t + H)(q) - g.at(t - H)(q)) / (2 * H)
    exact = g.rate_values(q, t)
    scale = float(np.abs(exact).max() + g.at(t)(q).max() * _speed(g, t, region.diameter) / region.diameter)
    assert np.abs(fd - exact).max() <= RTOL * scale, (fd, exact)


@settings(max_examples=40)
@given(S.convex_regions(), st.data())
def test_centroid_rates_are_the_time_derivatives_of_the_centroids(region, data):
    g = data.draw(moving_mixtures(region))
    n = data.draw(st.integers(1, 6))
    z = data.draw(S.agent_configurations(region, min_agents=n, max_agents=n))
    t = data.draw(st.floats(0.0, 0.5))
    rate = centroid_rate(tessellate(z, region, g.at(t)), g, t)
    H = _step(g, t, region.diameter)
    plus, minus = tessellate(z, region, g.at(t + H)), tessellate(z, region, g.at(t - H))
    fd_c = (plus.centroid - minus.centroid) / (2 * H)
    fd_m = (plus.mass - minus.mass) / (2 * H)
    D = region.diameter
    speed = _speed(g, t, D)
    assert np.abs(rate.centroid_rate - fd_c).max() <= RTOL * speed, (rate.centroid_rate, fd_c)
    assert np.abs(rate.mass_rate - fd_m).max() <= RTOL * float(plus.mass.sum()) * speed / D


@settings(max_examples=20)
@given(S.convex_regions(), st.data())
def test_a_polynomial_density_under_its_exact_rule_has_exact_rates(region, data):
    a, b = data.draw(st.floats(0.1, 2.0)), data.draw(st.floats(-1.0, 1.0))
    c = region.vertices.mean(0)
    D = region.diameter

    def phi(q, t):
        return 1.0 + a * t + b * np.sin(t) * ((q[:, 0] - c[0]) / D) ** 2

    def phi_t(q, t):
        return a + b * np.cos(t) * ((q[:, 0] - c[0]) / D) ** 2

    d = MovingFunctionDensity(phi, phi_t, degree=4)  # phi and phi_t are quadratics in q: exact
    n = data.draw(st.integers(1, 6))
    z = data.draw(S.agent_configurations(region, min_agents=n, max_agents=n))
    t = data.draw(st.floats(0.0, 2.0))
    rate = centroid_rate(tessellate(z, region, d.at(t)), d, t)
    H = 1e-4
    plus, minus = tessellate(z, region, d.at(t + H)), tessellate(z, region, d.at(t - H))
    fd_c = (plus.centroid - minus.centroid) / (2 * H)
    assert np.abs(rate.centroid_rate - fd_c).max() <= 1e-6 * D * (a + abs(b))
