"""The thesis's numbers for the real-time system (3.5.2, 3.5.3, Fig 3.14, Fig 3.16, Table 3.7)."""

REALTIME = {"accuracy": 84.0, "latency_ms": {"preprocess": 110.0, "classify": 40.0}}
SNAPSHOT_TRIGGER_MS = 300.0  # "the activity of flexor muscles exceeds its relevant threshold for 300ms" (3.5.2)
CONTROL = {
    "success_rate_blocks_1_5": 73.0, "success_rate_block_6": {"M": 79.0, "D": 86.0},
    "success_with_acceptable_errors": {"M": 88.0, "D": 87.0},
    "trial_time_s": {"M": {"block_1": 21.4, "block_6": 16.7}, "D": {"block_1": 30.7, "block_6": 19.3}},
    # Table 3.7; for M, block 6 counts the *first* identified grasp, before any correction
    "table_3_7": {"M": {"seen": [75, 75, 62.5, 37.5, 75, 63], "unseen": [75, 75, 75, 87.5, 62.5, 75]},
                  "D": {"seen": [50, 75, 50, 87.5, 62.5, 87.5], "unseen": [81.2, 93.7, 56.2, 81.2, 62.5, 75]}},
}


def coverage(config) -> list:
    """What the real-time chapter reproduces in ``config``'s profile."""
    from ..coverage import ThesisItem

    w, r = config.webcam, config.realtime
    return [
        ThesisItem("Fig 3.11", "3.4.6", "reproduced", "05_realtime",
                   "every stage of the snapshot pipeline, OpenCV, with thin-object segmentation (before / after table)"),
        ThesisItem("Fig 3.14", "3.5.2", "simulated", "05_realtime",
                   f"24 objects x {w.views_per_object} synthetic webcam frames ({w.width}x{w.height}), 16 novel; the "
                   f"network also trained on {r.copies} domain-randomised frame(s) per turntable image, "
                   f"{r.seeds} training seed(s), with an ablation of each augmentation"),
        ThesisItem("Eq 3.1 and the 300 ms trigger", "3.4.7", "simulated", "05_realtime",
                   "simulated EMG through the thesis's processing, and the shortest flexion that fires"),
        ThesisItem("Fig 3.16 A-D", "3.5.3", "simulated", "05_realtime",
                   "a simulated user with stated assumptions, not the two volunteers; panel D without the thesis's "
                   "per-trial times, which it gives only in the figure"),
        ThesisItem("Table 3.7", "3.5.3", "simulated", "05_realtime", "block 6 scored on the first and the final grasp"),
        ThesisItem("3.7.4 automatic correction", "3.7.4", "simulated", "05_realtime",
                   "proposed, never tested by the thesis: tested here in simulation"),
        ThesisItem("3.7.5 lateral grip", "3.7.5", "simulated", "05_realtime",
                   "future work in the thesis: a fifth grip in the labelling rule, hand, controller and widgets, "
                   "the real-time test with five grips; the CNN's WOC / BOC with five grips in 02_cnn"),
    ]
