"""Grasp detection (thesis chapter 4): rectangle geometry and the Cornell metric, belief maps,
the crop around the object and its inverse, the ranking of hypotheses, the detector
(multi-hypothesis FCRN) with ``fit`` / ``predict`` / ``save`` / ``load``, its evaluation, the
experiments ``fcrn`` and ``fcrn-recipe``, the ``predict-grasp`` command and the chapters'
tables and verdicts."""
