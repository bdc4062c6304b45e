"""The thesis's numbers for the real-time system (3.5.2, 3.5.3, 3.7.7, Fig 3.14, Fig 3.16, Table 3.7)."""

from ..grip.thesis import LATENCY_MS

# the computer-based test's accuracy (Fig 3.14 of 3.5.2, stated in 3.7.7); its latencies are the
# user tests' laptop's (3.5.3: "pre-processing and classification were respectively ~110ms and ~40ms")
REALTIME = {"accuracy": 84.0, "latency_ms": {"preprocess": 110.0, "classify": 40.0}}
SNAPSHOT_TRIGGER_MS = 300.0  # "the activity of flexor muscles exceeds its relevant threshold for 300ms" (3.5.3)
TOTAL_MS = 450.0  # 3.5.3: "the total time required to achieve a correct classification sums up to ~450ms"
# 3.5.2, the computer-based test ("the camera could be activated by a laptop", 3.4.6): "feature extraction and
# classification ... 78 +- 6 ms and 3 +- 0.03 ms"
COMPUTER_TEST_MS = {"features": LATENCY_MS["features"], "features_sd": 6.0, "classify": LATENCY_MS["classify"]}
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
                   "every stage of the snapshot pipeline, OpenCV, with thin-object segmentation (before / after table)"
                   + (", and the mask refined by GrabCut in its box (beyond the thesis; mask IoU and accuracy with and "
                      "without)" if r.refine_iters > 0 else "")
                   + (", and the snapshot sized by the object's distance from the webcam's depth channel (beyond the "
                      "thesis, which proposes it in 5.4.2; accuracy with and without)" if r.depth_rescale else "")
                   + (", and the object's mask read from the depth channel where it stands out of the table's plane "
                      "(beyond the thesis; mask IoU and accuracy with and without)" if r.depth_segment_m > 0 else "")),
        ThesisItem("Fig 3.14", "3.5.2", "simulated", "05_realtime",
                   f"24 objects x {w.views_per_object} synthetic webcam frames ({w.width}x{w.height}), 16 novel; the "
                   f"network also trained on {r.copies} domain-randomised frame(s) per turntable image, "
                   f"{r.seeds} training seed(s), with an ablation of each augmentation"
                   + (", the loss weighted by inverse grip frequency (beyond the thesis; beside the same seeds "
                      "unweighted)" if r.class_weights else "")),
        ThesisItem("3.4.1 real training photographs", "3.4.1", "partly", "05_realtime",
                   f"the real-time network trained on COIL-100 (every {r.real_view_step}-th view, the package's grip "
                   "labels; ALOI with the user's own) instead of ALOI + Newcastle, alone and with the synthetic "
                   "library, and scored on Cornell photographs with DeGol et al.'s labels in three grips"),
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


def claims() -> list:
    """The checkable claims of the real-time chapter (3.5.2, 3.5.3), for the claims registry: on the
    network trained on the synthetic library (the real-photo variants are the chapter's own section)."""
    from ..claims import Claim, Quantity as Q, Rule, Source

    rt, ctl = Source("realtime"), Source("control")
    total = REALTIME["latency_ms"]["preprocess"] + REALTIME["latency_ms"]["classify"]
    b6 = CONTROL["success_rate_block_6"]
    return [
        Claim("realtime-84", "3.7.7", "The computer-based real-time test reaches 84 % (Fig 3.14, 3.5.2)", rt,
              (Q("accuracy", ("accuracy",), thesis=REALTIME["accuracy"], spread="seeds.runs[].accuracy"),),
              Rule("at_least", "accuracy", value=REALTIME["accuracy"]),
              ("05_realtime", "The snapshot pipeline and the computer-based test"),
              note="synthetic webcam frames; spread over the training seeds", datasets=("synthetic-webcam",)),
        Claim("realtime-time", "3.5.3", "The snapshot pipeline and the network take the thesis's time or less "
              "(about 110 and 40 ms on the user tests' laptop)", rt,
              (Q("pipeline + network", ("latency_ms.preprocess", "latency_ms.classify"), "sum", thesis=total,
                 unit=" ms"),
               Q("pipeline", ("latency_ms.preprocess",), thesis=REALTIME["latency_ms"]["preprocess"], unit=" ms"),
               Q("network", ("latency_ms.classify",), thesis=REALTIME["latency_ms"]["classify"], unit=" ms")),
              Rule("at_most", "pipeline + network", value=total),
              ("05_realtime", "The snapshot pipeline and the computer-based test"), note="medians on this CPU",
              datasets=("synthetic-webcam",)),
        Claim("correction-raises-success", "3.5.3", "Error correction raises block success (block 6 against "
              "blocks 1 to 5; in this simulation the user's learning from block to block favours block 6 by design)",
              ctl,
              (Q("block 6", ("success_rate_block_6",), thesis=b6["M"]),
               Q("blocks 1-5", ("success_rate_blocks_1_5",), thesis=CONTROL["success_rate_blocks_1_5"])),
              Rule("above", "block 6", "blocks 1-5"), ("05_realtime", "The simulated user and the six blocks"),
              note=f"simulated user; the thesis's block 6 is participant M's ({b6['M']:.0f} %; D {b6['D']:.0f} %)"),
    ]


def tables() -> list:
    """The real-time chapter's thesis numbers, for the dot plots of the results page."""
    from ..claims import Source, ThesisTable

    b6 = CONTROL["success_rate_block_6"]
    return [ThesisTable("3.5.2, Fig 3.14 (computer-based test)", Source("realtime"),
                        (("accuracy", "accuracy", REALTIME["accuracy"]),), datasets=("synthetic-webcam",)),
            ThesisTable("3.5.3, Fig 3.16 (blocks)", Source("control"),
                        (("blocks 1-5", "success_rate_blocks_1_5", CONTROL["success_rate_blocks_1_5"]),
                         ("block 6 (M)", "success_rate_block_6", b6["M"]),
                         ("block 6 (D)", "success_rate_block_6", b6["D"])))]
