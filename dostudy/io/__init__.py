"""Output of the study: figures (:mod:`.plotting`, matplotlib) and recordings (:mod:`.recording`, rerun).

The only layer that imports matplotlib or rerun; nothing in dostudy imports it (the notebooks do).
"""
