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
MAPS_GAIN = (2.0, 3.0)  # grasp maps add "at least 2-3%" (5.4.2, l.2025)
MULTITASK_COST = 2.0  # multi-task costs about 2 % grasp accuracy (BOC; 5.3.4, l.1931) ...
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


def claims() -> list:
    """The checkable claims of chapter 5 (5.3.4 and 5.4.2), for the claims registry."""
    from ..claims import Claim, Quantity as Q, Rule, Source
    from .report import COST_RANGE

    mt, fu, ch8 = Source("multitask"), Source("fusion"), "08_fusion"
    t51, t52 = (ch8, "The multi-task FCRN (Table 5.1, Fig 5.9)"), (ch8, "The six designs (Table 5.2)")
    single, multi = T51["grasp single-task"]["boc"], T51["grasp concurrent"]["boc"]

    def acc(design: str, col: int = 1) -> Q:
        return Q(design, (f"boc.{design}.accuracy",), thesis=T52[design][col], spread=f"boc.{design}.accuracy_std")

    return [
        Claim("multitask-cost", "5.3.4", f"Learning depth beside the grasp maps costs about {MULTITASK_COST:g} % "
              f"grasp accuracy (BOC; here 0 to {COST_RANGE[1]:g} points)", mt,
              (Q("cost", ("boc.single.accuracy_top", "boc.multi.accuracy_top"), "diff", thesis=single - multi,
                 spread=("boc.single.accuracy_top_std", "boc.multi.accuracy_top_std"), unit=" points"),
               Q("single-task", ("boc.single.accuracy_top",), thesis=single),
               Q("multi-task", ("boc.multi.accuracy_top",), thesis=multi)),
              Rule("within", "cost", low=COST_RANGE[0], high=COST_RANGE[1]), t51),
        Claim("multitask-time", "5.3.4", f"The multi-task network takes about {MULTITASK_TIME:g} times the training "
              "time (here at least 1.5 times)", mt,
              (Q("time ratio", ("boc.train_time_ratio",), thesis=MULTITASK_TIME, unit=" x"),),
              Rule("at_least", "time ratio", value=1.5), t51),
        Claim("maps-add-a5", "5.4.2", f"Grasp maps add at least {MAPS_GAIN[0]:g} to {MAPS_GAIN[1]:g} % to grip "
              f"classification (here at least {MAPS_GAIN[0]:g} points; A5 against A1-1, BOC)", fu, (acc("A5"), acc("A1-1")),
              Rule("above", "A5", "A1-1", margin=MAPS_GAIN[0]), t52),
        Claim("maps-add-a6", "5.4.2", f"Grasp maps add at least {MAPS_GAIN[0]:g} to {MAPS_GAIN[1]:g} % to grip "
              f"classification (here at least {MAPS_GAIN[0]:g} points; A6 against A1-1, BOC)", fu, (acc("A6"), acc("A1-1")),
              Rule("above", "A6", "A1-1", margin=MAPS_GAIN[0]), t52),
        Claim("depth-not-helping-a3", "5.4.2", "Depth does not help the grip (A3: RGB, maps and depth stacked, not "
              "above A1-1, BOC)", fu, (acc("A3"), acc("A1-1")), Rule("above", "A3", "A1-1", expect=False), t52),
        Claim("depth-not-helping-a2", "5.4.2", "Depth does not help the grip (A2: depth and maps learnt beside the "
              "grip, not above A1-1, BOC)", fu, (acc("A2"), acc("A1-1")), Rule("above", "A2", "A1-1", expect=False), t52),
    ]


def tables() -> list:
    """Tables 5.1 and 5.2, for the dot plots of the results page."""
    from ..claims import Source, ThesisTable

    t51 = tuple((f"{cv.upper()} {label}", f"{cv}.{key}.accuracy_top", T51[name][cv])
                for cv in ("woc", "boc") for label, key, name in (("single-task", "single", "grasp single-task"),
                                                                  ("multi-task", "multi", "grasp concurrent")))
    t52 = tuple((f"{cv.upper()} {d}", f"{cv}.{d}.accuracy", T52[d][i]) for i, cv in enumerate(("woc", "boc"))
                for d in T52)
    return [ThesisTable("Table 5.1", Source("multitask"), t51), ThesisTable("Table 5.2", Source("fusion"), t52)]
