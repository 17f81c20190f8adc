"""The public NSS / IEEJ HDD benchmark (track following), facts sheet ``nss-hdd-benchmark.md``.

* :mod:`.disturbances` -- the four disturbances (force, sensor noise, flutter, RRO), sec. 4;
* :mod:`.loop` -- the loop as wired in ``SimTrackFollowing.mdl`` (sec. 5), lifted to one
  single-rate closed loop at ``Ts`` per case; stability, margins, PES simulation;
* :mod:`.evaluation` -- the benchmark's PES metrics (RPEpp, NRPE 3 sigma, TPEpp, spectrum),
  sec. 6, and their analytic counterparts;
* :mod:`.reference` -- the benchmark's PID + notch design (sec. 7) and :func:`evaluate_cases`.
"""
