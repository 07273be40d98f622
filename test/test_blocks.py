"""Fuzzy, RBF, switching and LQR blocks on inputs with known answers."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIG
from robotctl_ros.blocks.fuzzy import GaussianSingletonFuzzy
from robotctl_ros.blocks.lqr import LqrError, dare, dlqr_gain, sampled_lqr_gain, zoh
from robotctl_ros.blocks.rbf import GaussianRBF
from robotctl_ros.control.base import Measured
from robotctl_ros.reference.base import Desired
from robotctl_ros.scenario import load_scenario

LAW = load_scenario(CONFIG / "scara_rbfnn_fsmc.yaml").controller().law


def test_sgn_and_shifted_sigmoid():
    """Sign SMC: u = -K sgn(s) with sgn(0) = 0; the RBFNN-FSMC's corrective term
    -K(s) (2/(1 + e^{-a s}) - 1), overflow-free at large s."""
    smc = load_scenario(CONFIG / "scara_smc.yaml").controller().law
    s = np.array([-2.0, -0.1, 0.0])
    _, u, sig = smc.step(0.0, smc.initial_state(), Measured(np.zeros(3), s),
                         Desired(np.zeros(3), np.zeros(3), np.zeros(3)))
    np.testing.assert_array_equal(sig, s)
    np.testing.assert_array_equal(u, -np.array(smc.params.k) * [-1, -1, 0])
    n, a = 3, LAW.params.sigmoid_slope
    for value in (-0.3, 0.01, 0.2, 1e4):
        q = np.array([0.0, 0.0, value / LAW.params.lam[2]])
        _, _, sig = LAW.step(0.0, LAW.initial_state(), Measured(q, np.zeros(3)),
                             Desired(np.zeros(3), np.zeros(3), np.zeros(3)))
        K, u_c = sig[n + 2], sig[3 * n + 2]
        assert u_c == pytest.approx(-K * (2 / (1 + np.exp(-a * value)) - 1), rel=1e-13,
                                    abs=1e-15)


def test_fuzzy_input_sets_as_models_file():
    """7 Gaussian sets NB..PB at s_max·{-1..1} step 1/3, width s_max/3."""
    f = LAW.fuzzy_k
    np.testing.assert_allclose(f.alpha[0], np.linspace(-1, 1, 7))
    np.testing.assert_allclose(f.sigma, 1 / 3)
    mu = f.memberships(np.array([0.0, 1 / 3, -1.0]))
    assert mu[0].argmax() == 3 and mu[1].argmax() == 4 and mu[2].argmax() == 0
    np.testing.assert_allclose(mu.max(axis=1), 1.0)
    # neighbouring sets cross at exp(-1/4) halfway between centres
    np.testing.assert_allclose(f.memberships(np.array([1 / 6] * 3))[0, 3:5], np.exp(-0.25))


@pytest.mark.parametrize("rule, output_set", list(enumerate([3, 2, 1, 0, 1, 2, 3])))
def test_rule_table_each_entry(rule, output_set):
    """Firing only rule m (theta one-hot) returns psi_m; the law maps set m to its output."""
    theta = LAW.fuzzy_k.theta
    levels = np.array([0.0, 1 / 3, 2 / 3, 1.0])
    np.testing.assert_allclose(theta[:, rule], np.array([60.0, 40.0, 100.0]) * levels[output_set])


def test_fuzzy_gain_values():
    K = LAW.fuzzy_k
    k0 = K(np.zeros(3))
    kmax = K(np.array([1.0, -1.0, 5.0]))  # 5.0 is clipped to s_max
    kmax_par = np.array([60.0, 40.0, 100.0])
    # at s = 0: Z fires fully, its neighbours at distance 1/3, 2/3, 1 with exp(-1), -4, -9
    e = np.exp(-np.array([1.0, 4.0, 9.0]))
    np.testing.assert_allclose(k0, kmax_par * (2 * e @ [1 / 3, 2 / 3, 1]) / (1 + 2 * e.sum()))
    # at |s| = s_max: PB fires fully, PM, PS, Z, ... at distances 1/3, 2/3, 1, ...
    e = np.exp(-np.arange(7.0) ** 2)
    levels = np.array([1.0, 2 / 3, 1 / 3, 0.0, 1 / 3, 2 / 3, 1.0])
    np.testing.assert_allclose(kmax, kmax_par * (e @ levels) / e.sum())
    s = np.linspace(-1, 1, 2001)
    ks = np.array([K(np.full(3, v))[0] for v in s])
    np.testing.assert_allclose(ks, ks[::-1], atol=1e-12)  # symmetric in |s|
    assert np.all(np.diff(ks[1000:]) > 0)  # monotone in |s|, continuous
    assert np.abs(np.diff(ks)).max() < 0.2


def test_fuzzy_rejects_bad_shapes():
    with pytest.raises(ValueError, match="sigma must be > 0"):
        GaussianSingletonFuzzy(np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="channels, rules"):
        GaussianSingletonFuzzy(np.zeros(2), np.ones(2), np.zeros(2))


def test_rbf_hidden_output_and_descent():
    rbf = GaussianRBF(np.array([-2.0, -1.0, 0.0, 1.0, 2.0]),
                      np.array([0.1, 0.25, 0.4, 0.55, 0.7]))
    s = np.array([0.5, -0.5, 1.0])
    d2 = ((s[None, :] - rbf.c[:, None]) ** 2).sum(axis=1)
    g = rbf.hidden(s)
    np.testing.assert_allclose(g, np.exp(-d2 / (2 * rbf.sigma**2)))
    assert g[2] == pytest.approx(np.exp(-1.5 / 0.32))



def test_rbfnn_law_output_and_descent():
    """u_eq = Wᵀ g(s) and W_{k+1} = W_k - Ts η g sᵀ, from the law's kernel."""
    W = np.arange(15.0) / 15.0
    m = Measured(np.array([0.1, 0.2, 0.3]), np.array([0.05, -0.1, 0.2]))
    d = Desired(np.zeros(3), np.zeros(3), np.zeros(3))
    W_next, u, signals = LAW.step(0.0, W, m, d)
    s = m.dq + np.array(LAW.params.lam) * m.q
    g = LAW.rbf.hidden(s)
    n = 3
    np.testing.assert_allclose(signals[:n], s, rtol=1e-15)
    np.testing.assert_allclose(signals[2 * n:3 * n], W.reshape(5, 3).T @ g, rtol=1e-13)
    np.testing.assert_allclose(W_next.reshape(5, 3),
                               W.reshape(5, 3) - LAW.Ts * LAW.params.eta * np.outer(g, s),
                               rtol=1e-14)
    np.testing.assert_allclose(u, signals[2 * n:3 * n] + signals[3 * n:4 * n], rtol=1e-15)


def test_law_step_is_pure():
    """Same inputs, same state: same outputs; the passed state is not modified."""
    W = np.ones(15)
    m = Measured(np.array([0.1, 0.2, 0.3]), np.zeros(3))
    d = Desired(np.ones(3), np.zeros(3), np.zeros(3))
    a = LAW.step(0.0, W, m, d)
    b = LAW.step(0.0, W, m, d)
    assert np.array_equal(W, np.ones(15))
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)


def test_zoh_of_a_double_integrator():
    Phi, Gamma = zoh(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), 0.1)
    np.testing.assert_allclose(Phi, [[1.0, 0.1], [0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(Gamma, [[0.005], [0.1]], atol=1e-15)


def test_scalar_riccati_is_the_root_of_its_quadratic():
    """x+ = a x + b u: b² P² + (r - a² r - q b²) P - q r = 0, G = a b P / (r + b² P)."""
    a, b, q, r = 1.2, 0.5, 2.0, 0.3
    c = r - a * a * r - q * b * b
    P = (-c + np.sqrt(c * c + 4 * b * b * q * r)) / (2 * b * b)
    A, B = np.array([[a]]), np.array([[b]])
    np.testing.assert_allclose(dare(A, B, np.array([[q]]), np.array([[r]])), [[P]], rtol=1e-12)
    np.testing.assert_allclose(dlqr_gain(A, B, np.array([[q]]), np.array([[r]])),
                               [[a * b * P / (r + b * b * P)]], rtol=1e-12)


def test_sampled_lqr_solves_the_riccati_equation_and_stabilises():
    rng = np.random.default_rng(3)
    A, B, Ts = rng.normal(size=(6, 6)), rng.normal(size=(6, 2)), 0.01
    Q, R = np.eye(6), np.diag([1.0, 2.0])
    Phi, Gamma = zoh(A, B, Ts)
    P, G = dare(Phi, Gamma, Q * Ts, R * Ts), sampled_lqr_gain(A, B, Q, R, Ts)
    K = np.linalg.solve(R * Ts + Gamma.T @ P @ Gamma, Gamma.T @ P @ Phi)
    residual = Q * Ts + Phi.T @ P @ Phi - Phi.T @ P @ Gamma @ K - P
    assert np.abs(residual).max() < 1e-9 * np.abs(P).max()
    np.testing.assert_allclose(G, K, rtol=1e-12)
    assert np.abs(np.linalg.eigvals(Phi - Gamma @ G)).max() < 1.0
    assert np.abs(np.linalg.eigvals(Phi)).max() > 1.0          # it had something to do


def test_lqr_refuses_an_unstabilisable_pair():
    A = np.diag([1.0, -1.0])                              # the unstable mode has no input
    with pytest.raises(LqrError, match="not stabilisable"):
        sampled_lqr_gain(A, np.array([[0.0], [1.0]]), np.eye(2), np.eye(1), 0.01)
