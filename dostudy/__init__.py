"""dostudy: stability-guaranteed disturbance observer design.

A library and executable book reproducing W. Kim and S. Suh, "Suboptimal Disturbance
Observer Design Using All Stabilizing Q Filter for Precise Tracking Control", Mathematics
2020, 8, 1434 (doi:10.3390/math8091434).

Architecture
------------
Layers, each importing only the layers above it in this list (enforced by
``tests/test_architecture.py``, which reads the imports)::

    errors, validation   foundation: typed errors, argument checks
    lti/                 LTI numerics [rad/s]: conversions, realizations, the one frequency
                         evaluator, the one margin engine, the H-infinity norm
    models/              classification (Definition 1, Table 3), eq. (15), HDD and example
                         plants, weights (eq. 2); Tables 1-2 shipped as package data
    synthesis/           generalized plant (eq. 12) with its own .lft, loop shift (the one
                         Q/(1-Q)), LMI and Riccati routes, design_q and Theorem 1
    do/                  inverse models, compensators, one DisturbanceObserver for every model
                         type and both wirings, the metric M and its optimizer, orders
    servo/               outer loop (eq. 28), the servo interconnection, the stability limit
    simulation           exact sampled simulation of the loops
    studies/hdd/         the paper's study: one frozen StudyConfig ([Hz]), interpretations,
                         pipeline, analyses, claims, the sampled servo (sampled.py)
    studies/nss/         the public NSS HDD benchmark: disturbances, the lifted multirate
                         loop, its evaluation, the reference design, DO designs, robust DO
    studies/sweep.py     one sweep helper over a standard executor (processes, dask)
    io/                  figures (matplotlib), recordings (rerun), the filter export
    app/, __main__       the design command ``python -m dostudy design CONFIG.toml``: the
                         only layer besides io that imports io; imported by nothing

Where a new thing goes: a new DO variant is a constructor in ``do/`` returning
:class:`~dostudy.do.observer.DisturbanceObserver`; a new classical margin goes in
``lti/margins.py``, a new DO-design metric in ``do/metric.py``; a new study constant is a
field of :class:`~dostudy.studies.hdd.config.StudyConfig`; a new study is a folder under
``studies/``.  Book tooling (recording paths, the staged web viewer) lives in the
repository's ``tools/``, benchmarks in ``benchmarks/``.

Two choices differ from the first sketch of this layout: ``simulation`` sits above ``servo``
(it simulates any state-space loop, so it needs only ``lti``; placing it there keeps the
servo free of sampling), and ``synthesis`` sits below ``do`` because the DO needs the loop
shift ``Q/(1 - Q)`` that the synthesis owns (the synthesis never needs the DO).
"""

__version__ = "0.1.0"
