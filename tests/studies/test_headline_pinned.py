"""The HDD study's headline numbers, pinned (issue: they were checked only by nbval, as text).

``PAPER_READING`` is the reading the study used before the fair-comparison defaults (the
paper-level Q, the metric on the DO loop, a 1 kHz conventional Q). The paper-level Q is the
certified central controller of the regularized problem at 0.2 % above the best verified level
(``StudyConfig.q_method``): the values below are the same under the Haswell, Sandybridge and
Prescott OpenBLAS kernels to 2e-6 (``tools/portability.py``; the LMI point used before moved in the
4th digit). Tolerances: band edges and percentages ``rtol = 1e-3`` (their printed precision),
margins ``rtol = 1e-4``.
"""

import pytest
from numpy.testing import assert_allclose

from dostudy.studies import hdd

#: The earlier default reading, kept as a named alternative of every option.
PAPER_READING = dict(design_level="paper", metric_loop="do", baseline_rule="w1_cutoff")


@pytest.fixture(scope="module", params=["no_do", "conventional"])
def headline(request):
    return request.param, hdd.headline_figures(reference=request.param, **PAPER_READING)


PINNED = {
    # reference: (S band [Hz], T band [Hz], PES improvement sim / exact [%], max degradation [dB])
    "no_do": ((1.0, 1830.51), (1.0, 1830.51), 61.883, 62.067, None),
    "conventional": ((9.8706, 5818.54), (9.8706, 5818.54), 28.001, 27.982, 15.782),
}


def test_headline_bands_and_pes(headline):
    ref, h = headline
    s_band, t_band, pes, pes_exact, degradation = PINNED[ref]
    assert_allclose(h["S_band_hz"], s_band, rtol=1e-3)
    assert_allclose(h["T_band_hz"], t_band, rtol=1e-3)
    assert_allclose(h["pes_improvement_pct"], pes, rtol=1e-3)
    assert_allclose(h["pes_improvement_analytic_pct"], pes_exact, rtol=1e-3)
    if degradation is None:
        assert not h["T_worse_below_hz"]
    else:
        assert h["T_worse_below_hz"]
        assert_allclose(h["T_max_degradation_db"], degradation, rtol=1e-3)


def test_headline_design_numbers(headline):
    _, h = headline
    assert h["stable"]
    assert (h["q_order"], h["do_order"]) == (6, 8)
    assert_allclose(h["gamma"], 3.09210, rtol=1e-5)
    assert_allclose(h["stability_limit_hz"], 2550.80, rtol=1e-4)
    assert_allclose(h["compensator_tau_hz"], 13333.75, rtol=1e-4)
    assert_allclose(h["compensator_zeta"], 1.0, rtol=1e-9)  # on the search box (the DO-loop reading)
    assert_allclose(h["M"], 265.007, rtol=1e-4)
    assert_allclose((h["crossover_hz"], h["gm_db"], h["pm_deg"]), (960.0, 10.1945, 42.6248), rtol=1e-4)


#: loop -> (crossover [Hz], GM [dB], PM [deg], r1, r2): notebook 05, "loop metrics" table
LOOPS = {
    "outer": (959.9996, 10.194544, 42.624818, 0.598443, 0.523184),
    "total_conventional": (1445.368, 8.323462, 38.357418, 0.488702, 0.763016),
    "do_conventional": (650.2437, 17.045528, 64.798704, 0.772198, 0.348197),
    "total_proposed": (1562.916, 10.629865, 41.511587, 0.541296, 0.465447),
    "do_proposed": (832.9978, 54.472361, 59.249326, 0.815930, 0.00188965),
}


def test_loop_margins_pinned():
    table = hdd.loop_metrics(hdd.build_study(**PAPER_READING)).set_index("loop")
    assert set(table.index) == set(LOOPS)
    for loop, expected in LOOPS.items():
        row = table.loc[loop]
        assert bool(row["stable"]), loop
        got = (row["crossover_hz"], row["gm_db"], row["pm_deg"], row["r1"], row["r2"])
        assert_allclose(got, expected, rtol=1e-4, err_msg=loop)
