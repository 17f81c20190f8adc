"""Studies built on the library: each a frozen config, its interpretations, a pipeline and its claims.

* :mod:`.hdd` -- the paper's HDD application (Section 4).

Imports every library layer; nothing in the library imports a study.
"""
