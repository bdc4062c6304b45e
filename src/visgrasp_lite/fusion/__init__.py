"""Depth, grasp maps and grip classification (thesis chapter 5): the grip labels and folds,
depth targets and their normalisation, the multi-task FCRN (depth and M grasp maps, and the
grip as a third task for design A2), the six fusion designs A1 to A6 with ``fit`` /
``predict`` / ``predict_proba``, the experiments ``multitask`` and ``fusion``, the
``predict-grip`` command and the chapter's tables, verdicts and figures."""
