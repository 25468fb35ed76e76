"""The analytic relations of section 2 (eqs 1-3, 7, 12-15, 18-23) and section 4.2 (eqs 30-34)."""

from fractions import Fraction

import numpy as np
import pytest
from scipy import integrate, special

from psng import theory
from psng.filters.wavelets import mhw_real, mhw_transfer, peak_ratio
from psng.labels import MHW_ORDERS

SKEWNESS = {1: Fraction(4, 9), 2: Fraction(22, 81), 3: Fraction(1240, 6561)}
KURTOSIS = {1: Fraction(15, 32), 2: Fraction(2547, 8192), 3: Fraction(61731, 262144)}


@pytest.mark.parametrize("n", MHW_ORDERS)
def test_skewness_and_kurtosis_factors_are_the_papers_fractions(n):
    # eqs 18-23: the factors come from C_3n, C_4n (eq. 15, quadrature to 1e-13) through
    # eqs 7, 13, 14; the issue asks for agreement to 1e-6.
    assert theory.skewness_factor(n) == pytest.approx(float(SKEWNESS[n]), rel=1e-6)
    assert theory.kurtosis_factor(n) == pytest.approx(float(KURTOSIS[n]), rel=1e-6)
    assert Fraction(theory.skewness_factor(n)).limit_denominator(10**6) == SKEWNESS[n]
    assert Fraction(theory.kurtosis_factor(n)).limit_denominator(10**6) == KURTOSIS[n]


@pytest.mark.parametrize("beta", [0.5, 1.0, 1.7, 3.0])
def test_factors_do_not_depend_on_beta(beta):
    # eqs 18-23 hold at any scale: the beta dependence of eqs 7, 13, 14 cancels exactly
    # (1e-10: quadrature precision).
    for n in MHW_ORDERS:
        assert theory.skewness_factor(n, beta) == pytest.approx(theory.skewness_factor(n, 1.0), rel=1e-10)
        assert theory.kurtosis_factor(n, beta) == pytest.approx(theory.kurtosis_factor(n, 1.0), rel=1e-10)


@pytest.mark.parametrize("n", MHW_ORDERS)
def test_real_space_wavelet_is_the_transform_of_eq3(n):
    # psi_n(x) (Laguerre form of eq. 1) against the Hankel transform of eq. 3:
    # psi(x) = (1/2pi) int psi^(k) J0(kx) k dk.  1e-9: quadrature accuracy.
    for x in (0.0, 0.7, 1.5, 3.0):
        val, _ = integrate.quad(lambda k, x=x: mhw_transfer(k, n, 1.0) * special.j0(k * x) * k, 0, 60, limit=400, epsabs=1e-14)
        assert mhw_real(x, n) == pytest.approx(val / (2 * np.pi), abs=1e-9)


def test_beam_factor_eq13_is_eq12_with_a_gaussian_kernel():
    # eq. 13 is eq. 12 for phi = exp(-x^2/2 gamma^2) / (2 pi gamma^2).  1e-9: quadrature.
    pixel, gamma = 1.0, 1.9
    kernel = lambda r: np.exp(-0.5 * (r / gamma) ** 2) / (2 * np.pi * gamma**2)  # noqa: E731
    for m in (2, 3, 4):
        assert theory.beam_cumulant_factor(m, pixel, gamma) == pytest.approx(theory.filter_cumulant_factor(m, kernel, pixel), rel=1e-9)


@pytest.mark.parametrize("n", MHW_ORDERS)
def test_mhw_factor_eq14_is_eq12_with_beam_times_wavelet(n):
    # eq. 14 is eq. 12 for the kernel beam * Psi_n(R): built here in real space by a
    # Hankel transform of the product of the two transforms (independent of eq. 14's
    # algebra).  1e-6: the nested quadrature.
    pixel, gamma, scale = 1.0, 2.0, 2.6

    def kernel(r):
        f = lambda k: mhw_transfer(k, n, scale) * np.exp(-0.5 * (k * gamma) ** 2) * special.j0(k * r) * k  # noqa: E731
        return integrate.quad(f, 0, 40.0 / gamma, limit=400, epsabs=1e-13)[0] / (2 * np.pi)

    rs = np.linspace(0, 12 * np.hypot(scale, gamma), 1201)
    ks = np.array([kernel(r) for r in rs])
    for m in (3, 4):
        numeric = pixel ** (2 * (m - 1)) * integrate.simpson(ks**m * 2 * np.pi * rs, x=rs)
        assert theory.mhw_cumulant_factor(m, n, scale, pixel, gamma) == pytest.approx(numeric, rel=1e-6)


@pytest.mark.parametrize("n", MHW_ORDERS)
def test_peak_ratio_eq7(n):
    # eq. 7 from the transforms: the filtered peak of a point source is
    # (1/2pi) int psi^(kR) exp(-k^2 gamma^2/2) k dk, the beam peak 1/(2 pi gamma^2).
    gamma, beta = 1.3, 1.4
    peak_w = integrate.quad(lambda k: mhw_transfer(k, n, beta * gamma) * np.exp(-0.5 * (k * gamma) ** 2) * k, 0, np.inf)[0] / (2 * np.pi)
    peak_g = 1.0 / (2 * np.pi * gamma**2)
    assert peak_ratio(n, beta) == pytest.approx(peak_w / peak_g, rel=1e-10)


def test_powerlaw_cumulants_round_trip():
    # eqs 30-31 then eqs 32-34 give back (A, alpha): exact algebra, 1e-10.
    g, ap = 2.756e-9, 7.6e-7
    for amplitude, alpha in [(22.1, 2.32), (20.0, 2.35), (36.0, 1.97), (5.0, 3.2)]:
        for s_lim in (0.1, 0.5, 1.0):
            k3 = theory.powerlaw_k3(amplitude, alpha, s_lim, g, ap)
            k4 = theory.powerlaw_k4(amplitude, alpha, s_lim, g, ap)
            a_back, amp_back, reason = theory.powerlaw_from_cumulants(k3, k4, s_lim, g, ap)
            assert reason == ""
            assert a_back == pytest.approx(alpha, rel=1e-10)
            assert amp_back == pytest.approx(amplitude, rel=1e-10)


def test_eqs_32_to_34_outside_their_domain_give_nan_with_the_reason():
    # Eqs 30-31 hold for alpha < 4, i.e. K3 > 0, K4 > 0 and c = A_p K4 / (g K3 S_lim) < 1
    # (eq. 34; alpha = 4 - c / (1 - c)).  Outside, eqs 32-34 still evaluate to numbers (K3 =
    # -1e-20 gives a finite alpha between 4 and 5): they must give NaN and say why.  The
    # boundary c = 1 is built exactly (A_p = g = S_lim = 1, K4 = K3), and c just below it is
    # still solved (alpha large and negative), so the cut is at c = 1 and not elsewhere.
    g, ap, s_lim = 2.756e-9, 7.6e-7, 1.0
    k3, k4 = theory.powerlaw_k3(20.0, 2.3, s_lim, g, ap), theory.powerlaw_k4(20.0, 2.3, s_lim, g, ap)
    law = theory.powerlaw_from_cumulants(np.array([k3, -1e-20, 0.0, k3, k3, np.nan]), np.array([k4, k4, k4, -k4, 0.0, k4]), s_lim, g, ap)
    assert list(law.reason) == ["", "k3<=0", "k3<=0", "k4<=0", "k4<=0", "not_finite"]
    assert law.alpha[0] == pytest.approx(2.3, rel=1e-12) and np.isnan(law.alpha[1:]).all() and np.isnan(law.amplitude[1:]).all()
    edge = theory.powerlaw_from_cumulants(np.array([1.0, 1.0, 1.0]), np.array([1.0, 1.0 - 1e-9, 2.0]), 1.0, 1.0, 1.0)
    assert list(edge.reason) == ["c>=1", "", "c>=1"]
    assert np.isnan(edge.alpha[[0, 2]]).all() and edge.alpha[1] < -1e8
    one = theory.powerlaw_from_cumulants(-1e-20, k4, s_lim, g, ap)  # scalars in, scalars out
    assert np.isnan(one.alpha) and np.isnan(one.amplitude) and one.reason == "k3<=0"


def test_powerlaw_cumulants_are_the_count_integrals():
    # eqs 30-31 are eqs 27 and 29 for dn/dS = A S^-alpha from 0: with S_min -> 0 the
    # counts model's exact moments converge to them (S_min = 1e-9 Jy leaves 1e-10).
    from psng.sky.counts import power_law

    g, ap, amplitude, alpha, s_lim = 2.756e-9, 7.6e-7, 22.0, 2.3, 0.8
    counts = power_law(amplitude, alpha, 1e-9, 10.0)
    assert theory.source_pixel_cumulant(3, counts, s_lim, g, ap) == pytest.approx(
        theory.powerlaw_k3(amplitude, alpha, s_lim, g, ap), rel=1e-9
    )
    assert theory.source_pixel_cumulant(4, counts, s_lim, g, ap) == pytest.approx(
        theory.powerlaw_k4(amplitude, alpha, s_lim, g, ap), rel=1e-9
    )
