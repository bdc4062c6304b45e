"""The real-time system (thesis 3.4.6 to 3.5.3, 3.7.4): the snapshot pipeline, simulated
muscles and the thesis's EMG processing, the controller and the one loop that drives it, a
simulated hand and user, the 6-block protocol, the widget panel, and the experiments
``realtime`` and ``control``."""
