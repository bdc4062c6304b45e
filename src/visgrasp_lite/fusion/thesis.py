"""The thesis's numbers for chapter 5 (depth, grasp maps and grip classification), in one place."""

# Table 5.1: grasp accuracy (%) on WOC / BOC, depth errors of the concurrent network, seconds per image
T51 = {"grasp concurrent": {"woc": 87.2, "boc": 88.6, "seconds": 0.13},
       "grasp single-task": {"woc": 91.1, "boc": 90.6, "seconds": 0.056},
       "depth MARE": {"woc": 0.21, "boc": 0.25},
       "depth RMSE cm": {"woc": 16.7, "boc": 22.82}}
# Table 5.2: grip accuracy (%) WOC / BOC and seconds per image (GPU)
T52 = {"A1-1": (83, 78, 0.07), "A1-2": (67, 63, 0.14), "A2": (69, 64, 0.13), "A3": (75, 71, 0.21),
       "A4": (83, 75, 0.13), "A5": (89, 81, 0.21), "A6": (90, 80, 0.21),
       "two-layer CNN": (85, 75, 0.15)}  # the chapter-3 CNN's ALOI numbers (l.1301) and CPU time, quoted
DEGOL_UNSEEN = 20.0  # DeGol et al. on unseen Cornell objects (l.2021), quoted
A5_HOUSEHOLD = 83.0  # A5 on real household objects (l.1998)
MAPS_GAIN = (2.0, 3.0)  # grasp maps add 2 to 3 % (l.2025)
MULTITASK_COST = 2.0  # multi-task costs about 2 % grasp accuracy (BOC) ...
MULTITASK_TIME = 2.0  # ... and about twice the training time (5.3.4)


def coverage(config) -> list:
    """What the fusion chapter reproduces in ``config``'s profile."""
    from ..coverage import ThesisItem

    f = config.fusion
    return [
        ThesisItem("Table 5.1", "5.3.4", "reproduced", "08_fusion",
                   f"multi-task and single-task FCRN (M = {f.hypotheses}) rerun on the same WOC / BOC folds "
                   f"({f.folds} each), grasp accuracy, depth RMSE and MARE, time per image"),
        ThesisItem("Fig 5.9", "5.3.4", "reproduced", "08_fusion", "training curves of both networks"),
        ThesisItem("Fig 5.8", "5.3.4", "reproduced", "08_fusion", "test images with depth and ranked maps"),
        ThesisItem("Table 5.2", "5.3.5", "reproduced" if not f.freeze_backbone else "partly", "08_fusion",
                   "A1-1 to A6 and the two-layer CNN on the same folds" +
                   (", backbones frozen (only new layers learn) in this profile" if f.freeze_backbone else "")),
        ThesisItem("Fig 5.11", "5.3.5", "not reproduced", "-", "household objects in front of a camera: no camera here"),
    ]
