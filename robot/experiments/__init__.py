"""Experiments on the SoftArm that figures and docs report, as importable code.

:mod:`.drift` runs the long-drift comparison of frozen and learning maps
(Fig. 11's long-drift figure and panel (c)); :mod:`.drift_store` keeps its runs;
:mod:`.positioning_tail` measures the TRN's positioning error on held-out targets for
variants of the corrections (issue 16, part 0).
"""
