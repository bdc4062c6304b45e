"""Grip classification (thesis 2.3 and 3.3 to 3.7): preprocessing, hand-made features, the
cross-validation protocol with its statistics, deep features, the experiments ``cnn-cv``,
``sift-vs-cnn`` and ``transfer``, and the tables and verdicts their chapters show."""
