"""Tables, sentences and verdicts of the real-time chapter, built from the ``realtime`` and
``control`` records."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from ..data.labels import GRIPS3, SHORT, THIN_CM, grip_rule
from ..results import ResultRecord
from ..verdicts import Verdict, at_least, fmt, higher
from . import thesis


def realtime_verdicts(rec: ResultRecord) -> list[Verdict]:
    """The computer-based test (3.5.2, Fig 3.14; its 84 % is stated in 3.7.7): the 24 objects'
    views right; and this book's own expectation that seen objects come out easier than novel
    ones (the thesis states none for this test, and found them alike with its users, Table 3.7)."""
    m, th = rec.metrics, rec.thesis
    return [at_least("The thesis's accuracy on the computer-based test (3.5.2, Fig 3.14; 84 % stated in 3.7.7)",
                     f"this run ({m['frames']} frames, {m['novel_objects']} of {m['objects']} objects novel)",
                     m["accuracy"], "the thesis's", th["accuracy"]),
            higher("Seen objects easier than novel ones (this book's expectation: the thesis states none for this "
                   "test, and with its users found seen and unseen objects alike, Table 3.7)", "seen",
                   m["accuracy_seen"], "novel", m["accuracy_novel"], ours=True)]


def latency_sentence(rec: ResultRecord, trigger_ms: float) -> str:
    """What a snapshot costs here: the flexion the controller waits for, and the computation,
    beside the thesis's laptop in the user tests (3.5.3: about 110 + 40 ms, about 450 ms with
    the 300 ms flexion) and its computer-based test (3.5.2: 78 and 3 ms)."""
    lat, th = rec.metrics["latency_ms"], rec.thesis["latency_ms"]
    compute = lat["preprocess"] + lat["classify"]
    desk = thesis.COMPUTER_TEST_MS
    return (f"A snapshot costs the {trigger_ms:.0f} ms of flexion over the threshold that the controller waits for, "
            f"then {lat['preprocess']:.1f} ms for the snapshot pipeline and preprocessing and {lat['classify']:.2f} ms "
            f"for the network (medians over this run's frames), {compute:.1f} ms of computation in all, "
            f"{trigger_ms + compute:.0f} ms from the moment the processed flexor signal crosses its threshold to the "
            f"grip. The thesis measured about "
            f"{th['preprocess']:.0f} and {th['classify']:.0f} ms on the laptop of its user tests (an Intel Core i7-4559U, "
            f"3.4.8), about {thesis.TOTAL_MS:.0f} ms in all with the flexion (3.5.3), and {desk['features']:.0f} ± "
            f"{desk['features_sd']:.0f} ms of feature extraction and {desk['classify']:.0f} ms of classification in "
            f"its computer-based test (3.5.2).")


def trigger_table(rec: ResultRecord) -> pd.DataFrame:
    """The shortest flexion that takes a snapshot, per activation level, for each calibrated seed."""
    trig = rec.metrics["trigger"]
    rows = {f"level {level}": {f"seed {s}": ms for s, ms in zip(trig["seeds"], v["shortest_ms"])}
            for level, v in trig["levels"].items()}
    return pd.DataFrame(rows).T.round(0)


def trigger_sentence(rec: ResultRecord) -> str:
    """What the 300 ms rule means once Eq 3.1 has smoothed the signal, from this run's sweep."""
    trig = rec.metrics["trigger"]
    rule = trig["rule_ms"]
    parts = [f"at level {lv}: {v['min']:.0f} to {v['max']:.0f} ms" for lv, v in trig["levels"].items()]
    shorter = [lv for lv, v in trig["levels"].items() if v["max"] < rule]
    longer = [lv for lv, v in trig["levels"].items() if v["min"] > rule]
    text = (f"The controller takes a snapshot when the *processed* flexor signal stays over its threshold for "
            f"{rule:.0f} ms, as the thesis says (3.4.7, 3.5.3). The shortest muscle contraction that does so, over "
            f"{len(trig['seeds'])} calibrated users: " + "; ".join(parts) + ".")
    if shorter:
        text += (f" So at level {', '.join(shorter)} a flexion shorter than {rule:.0f} ms fires: the 500 ms window "
                 "keeps the smoothed signal over the threshold after the muscle has relaxed.")
    if longer:
        text += f" At level {', '.join(longer)} it takes longer than {rule:.0f} ms: the window dilutes a weak contraction."
    return text


def blocks_table(rec: ResultRecord) -> pd.DataFrame:
    """Per-block accuracy, success, error subtypes and times (Fig 3.16 A to C)."""
    blocks = pd.DataFrame(rec.metrics["per_block"]).T
    cols = ["accuracy", "success_rate", "success_first_grasp", "success_with_acceptable", "error_subtype_1",
            "error_subtype_2", "trial_time_s", "snapshot_s", "preshape_s", "corrections"]
    return blocks[cols].astype(float).round(1)


def protocol_summary(rec: ResultRecord) -> pd.DataFrame:
    """This simulation beside the thesis's two volunteers, M and D (3.5.3)."""
    m, th = rec.metrics, rec.thesis
    with_acc = float(np.mean([v["success_with_acceptable"] for v in m["per_block"].values()]))
    return pd.DataFrame({
        "this simulation": [m["success_rate_blocks_1_5"], m["success_rate_block_6"], m["success_block_6_first_grasp"],
                            with_acc, m["per_block"]["1"]["trial_time_s"], m["per_block"]["6"]["trial_time_s"]],
        "thesis M": [th["success_rate_blocks_1_5"], th["success_rate_block_6"]["M"], None,
                     th["success_with_acceptable_errors"]["M"], th["trial_time_s"]["M"]["block_1"],
                     th["trial_time_s"]["M"]["block_6"]],
        "thesis D": [th["success_rate_blocks_1_5"], th["success_rate_block_6"]["D"], None,
                     th["success_with_acceptable_errors"]["D"], th["trial_time_s"]["D"]["block_1"],
                     th["trial_time_s"]["D"]["block_6"]]},
        index=["success, blocks 1-5 (%)", "success, block 6 with correction, final grasp (%)",
               "block 6, first grasp right (%)", "success counting acceptable errors (%)",
               "trial time, block 1 (s)", "trial time, block 6 (s)"]).round(1)


def table37(rec: ResultRecord) -> pd.DataFrame:
    """Table 3.7: success on seen and unseen objects per block, this simulation scored on the
    final grasp and on the first (the thesis's M in block 6), beside M and D."""
    m, th = rec.metrics["per_block"], rec.thesis["table_3_7"]
    t = pd.DataFrame({"seen, final (sim)": [m[str(k)]["success_seen"] for k in range(1, 7)],
                      "unseen, final (sim)": [m[str(k)]["success_unseen"] for k in range(1, 7)],
                      "seen, first (sim)": [m[str(k)]["success_seen_first"] for k in range(1, 7)],
                      "unseen, first (sim)": [m[str(k)]["success_unseen_first"] for k in range(1, 7)],
                      "seen M (block 6: first)": th["M"]["seen"], "unseen M (block 6: first)": th["M"]["unseen"],
                      "seen D": th["D"]["seen"], "unseen D": th["D"]["unseen"]}, index=range(1, 7))
    t.index.name = "block"
    return t.round(1)


def correction_table(rec: ResultRecord) -> pd.DataFrame:
    """Block 6 with manual re-capture against automatic correction (3.7.4), and without
    correction: success, and per trial the mean time, corrections and snapshots; then, of the
    trials whose first grip was wrong, how many each scheme fixed, by the first snapshot's aim."""
    rows = {}
    names = {"success_rate": "success (%)", "trial_time_s": "trial time (s, mean)",
             "corrections": "corrections per trial (mean)", "snapshots": "snapshots per trial (mean)"}
    for name, c in rec.metrics["correction"].items():
        rows[name] = {label: round(float(c[k]), 1 if k in ("success_rate", "trial_time_s") else 2)
                      for k, label in names.items()}
        rows[name]["first grip wrong (trials)"] = c["by_aim"]["first_wrong"]
        for aim in ("misaimed", "well_aimed"):
            g = c["by_aim"][aim]
            rows[name][f"{aim.replace('_', ' ')}: fixed / trials"] = f"{g['fixed']} / {g['trials']}"
    return pd.DataFrame(rows).T


def control_verdicts(rec: ResultRecord) -> list[Verdict]:
    """The thesis's protocol claims (3.5.3) and this book's correction test (3.7.4), decided by
    this simulation's numbers."""
    m, th = rec.metrics, rec.thesis
    b6, b15, t = th["success_rate_block_6"], th["success_rate_blocks_1_5"], th["trial_time_s"]
    out = [higher(f"Error correction raises the success rate (thesis: block 6 {b6['M']:.0f} % for M and {b6['D']:.0f} % "
                  f"for D, against {b15:.0f} % in blocks 1-5)", "block 6", m["success_rate_block_6"], "blocks 1-5",
                  m["success_rate_blocks_1_5"]),
           higher(f"Trials get faster from block 1 to block 6 (thesis: M {t['M']['block_1']} to {t['M']['block_6']} s, "
                  f"D {t['D']['block_1']} to {t['D']['block_6']} s)", "block 1", m["per_block"]["1"]["trial_time_s"],
                  "block 6", m["per_block"]["6"]["trial_time_s"], unit=" s")]
    a, man, none = m["correction"]["automatic"], m["correction"]["manual"], m["correction"]["none"]
    out.append(higher("Correction itself raises block 6's success (the same trials without correction; this book's "
                      "control, since the user also improves from block to block)", "with manual re-capture",
                      man["success_rate"], "without correction", none["success_rate"], ours=True))
    out.append(higher("Automatic correction (3.7.4, never tested by the thesis) is faster than manual re-capture",
                      "manual", man["trial_time_s"], "automatic", a["trial_time_s"], unit=" s", ours=True))
    out.append(at_least("Automatic correction is as successful as manual re-capture", "automatic correction",
                        a["success_rate"], "manual re-capture", man["success_rate"]))
    ma, aa = man["by_aim"]["misaimed"], a["by_aim"]["misaimed"]
    wa, wm = a["by_aim"]["well_aimed"], man["by_aim"]["well_aimed"]
    if ma["trials"] and wa["trials"]:
        text = (f"Of the block-6 trials whose first grip was wrong, {ma['trials']} had a badly aimed first snapshot and "
                f"{wa['trials']} a well aimed one. Manual re-capture fixed {ma['fixed']} of the badly aimed "
                f"({fmt(ma['fixed_pct'])}) and {wm['fixed']} of the well aimed ({fmt(wm['fixed_pct'])}); automatic "
                f"correction {aa['fixed']} ({fmt(aa['fixed_pct'])}) and {wa['fixed']} ({fmt(wa['fixed_pct'])}).")
        gap_bad = ma["fixed_pct"] - aa["fixed_pct"]
        gap_good = wm["fixed_pct"] - wa["fixed_pct"] if wm["trials"] else float("nan")
        # the explanation needs manual re-capture to be ahead on the badly aimed trials, and further
        # ahead there than on the well aimed ones: a smaller deficit is not an advantage
        holds = bool(gap_bad > 0 and not gap_good >= gap_bad)
        why = ("the explanation holds" if holds else
               "the explanation does not hold here: manual re-capture is not ahead on the badly aimed trials"
               if gap_bad <= 0 else "the explanation does not hold here: its lead is no larger on the badly aimed trials")
        out.append(Verdict("A bad picture is what automatic correction cannot fix (this book's explanation): manual "
                           "re-capture fixes more of the badly aimed first snapshots than automatic correction, by a "
                           "larger margin than on well aimed ones",
                           holds, text + f" Manual re-capture's advantage: {gap_bad:+.1f} points on badly aimed, "
                                         f"{gap_good:+.1f} on well aimed ({ma['trials']} and {wa['trials']} trials: one "
                                         f"trial moves the smaller share by {100 / max(1, min(ma['trials'], wa['trials'])):.0f} "
                                         f"points or less): {why}.",
                           {"advantage_misaimed": gap_bad, "advantage_well_aimed": gap_good}))
    return out


def _grip_cols(per_grip: dict[str, float]) -> dict[str, float]:
    return {f"{SHORT[g]} (%)": v for g, v in per_grip.items()}


def ablation_table(rec: ResultRecord) -> pd.DataFrame:
    """The real-time test per domain-randomisation variant: overall, seen, novel and per grip."""
    rows = {}
    names = {"none": "no augmentation (object on black, through the pipeline)", "all": "all"}
    for v, m in rec.metrics["variants"].items():
        name = names.get(v, f"all but {v[4:]}" if v.startswith("all-") else v)
        rows[name] = {"overall (%)": m["accuracy"], "seen (%)": m["accuracy_seen"], "novel (%)": m["accuracy_novel"],
                      **_grip_cols(m["per_grip"])}
    return pd.DataFrame(rows).T.round(1)


def ablation_sentence(rec: ResultRecord, spread: ResultRecord | None = None) -> str:
    """What each augmentation buys, read off this run's ablation: the change when it is left out;
    with ``spread`` (a ``realtime`` record), how far its networks trained with other seeds lie
    apart, to read the changes against."""
    v = rec.metrics["variants"]
    if "all" not in v:
        return "The ablation ran without the 'all' variant; nothing to compare."
    base = v["all"]["accuracy"]
    drops = {k[4:]: base - m["accuracy"] for k, m in v.items() if k.startswith("all-")}
    order = sorted(drops, key=drops.get, reverse=True)
    text = f"With every augmentation the test gets {base:.1f} %"
    if "none" in v:
        text += f" against {v['none']['accuracy']:.1f} % with none"
    text += (". Leaving one out (in brackets the change against all, negative where the test lost by leaving it "
             "out): " + "; ".join(f"without {k} {base - drops[k]:.1f} % ({-drops[k]:+.1f} points)" for k in order) + ".")
    if spread is not None:
        sd = spread.metrics["seeds"]
        if len(sd["runs"]) > 1:
            text += (f" For scale: the {len(sd['runs'])} networks of the main run, trained on the same data with "
                     f"other seeds, lie {sd['accuracy_max'] - sd['accuracy_min']:.1f} points apart; each variant here "
                     "is one network.")
    return text


def segmentation_frame(rec: ResultRecord) -> pd.DataFrame:
    """Per grip, the share of test frames whose object the pipeline found (box IoU >= 0.5), before and after."""
    seg = rec.metrics["segmentation"]
    return pd.DataFrame({"first pipeline (%)": seg["before"], "this pipeline (%)": seg["after"]}).rename(
        index=lambda g: SHORT.get(g, g)).round(1)


def _masks(rec: ResultRecord) -> dict[str, tuple[dict[str, float], dict[str, Any]]] | None:
    """The test's masks, in the order the pipeline builds them, each with its mean IoU per grip
    and the same network's results on it: the edge pipeline's, the edges refined by GrabCut
    (when the system also reads masks from depth) and the system's own; None when the system's
    pipeline has no stage after the edges."""
    m = rec.metrics
    iou, un = m.get("segmentation", {}).get("mask_iou"), m.get("unrefined")
    if iou is None or un is None:
        return None
    depth = "without_depth_mask" in m
    grabcut = _grabcut(rec)
    out = {"edges": (iou["edges"], un)}
    if depth and grabcut and "grabcut" in iou:
        out["edges + GrabCut"] = (iou["grabcut"], m["without_depth_mask"])
    out[("depth" if depth else "edges") + (" + GrabCut" if grabcut else "")] = (iou["refined"], m)
    return out


def _grabcut(rec: ResultRecord) -> bool:
    """Whether the run's system pipeline refined its masks by GrabCut (a record without the
    setting that has an unrefined row without a depth mask did: nothing else comes after the
    edges then)."""
    rt = rec.config.get("realtime", {})
    if "refine_iters" in rt:
        return rt["refine_iters"] > 0
    return "without_depth_mask" not in rec.metrics


def refinement_frame(rec: ResultRecord) -> pd.DataFrame | None:
    """Per grip, the snapshot mask's mean IoU with the object's own (over the frames whose box
    every one of these pipelines found) for each of the pipeline's masks (:func:`_masks`: from the edges alone, refined by GrabCut,
    read from the depth channel) and the same network's accuracy with each; None when the run
    did not refine."""
    masks = _masks(rec)
    if masks is None:
        return None
    cols = {f"mask IoU, {name}": iou for name, (iou, _) in masks.items()}
    cols.update({f"accuracy, {name} (%)": {**r["per_grip"], "all": r["accuracy"]} for name, (_, r) in masks.items()})
    return pd.DataFrame(cols).rename(index=lambda g: SHORT.get(g, g)).round(2)


def refinement_sentence(rec: ResultRecord) -> str:
    """What the stages after the edges (GrabCut, the depth channel's mask) bought on this run's
    test, from its own numbers."""
    masks = _masks(rec)
    if masks is None:
        return ("This run did not record the masks of its stages (its system pipeline has no stage after the edges: "
                "`realtime.refine_iters` and `realtime.depth_segment_m` are 0; or its network was trained on a real set).")
    m = rec.metrics
    names = list(masks)
    edges, final = masks["edges"][0], masks[names[-1]][0]
    worst = min((g for g in edges if g != "all"), key=edges.get)
    ious = ", ".join(f"{masks[n][0]['all']:.2f} ({n})" for n in names)
    accs = ", ".join(f"{masks[n][1]['accuracy']:.1f} % ({n}; novel objects {masks[n][1]['accuracy_novel']:.1f} %)"
                     for n in names)
    return (f"The mask's overlap with the object's own (IoU, over the test frames whose box every one of these "
            f"pipelines found): {ious}; for "
            f"{SHORT.get(worst, worst)} objects, the worst segmented by the edges, from {edges[worst]:.2f} to "
            f"{final[worst]:.2f}. The same network scores {accs}: the system's masks ({names[-1]}) "
            f"{m['accuracy'] - masks['edges'][1]['accuracy']:+.1f} points against the edges', at "
            f"{m['latency_ms']['preprocess']:.1f} ms for the whole pipeline per frame.")


def depth_frame(rec: ResultRecord) -> pd.DataFrame | None:
    """Per grip, the same network's accuracy without the depth channel (the snapshot at the
    nominal distance's scale, the mask from the edges), with each snapshot sized by the depth's
    distance, and, when the system also reads the mask from depth, with both; None when the run
    did not use depth."""
    nd = rec.metrics.get("without_depth")
    if nd is None:
        return None
    m = rec.metrics

    def col(r: dict[str, Any]) -> dict[str, float]:
        return {**r["per_grip"], "all": r["accuracy"], "novel": r["accuracy_novel"]}

    sized = bool(m.get("distance"))
    cols = {"no depth (%)": col(nd)}
    if sized:
        cols["sized by distance (%)"] = col(m.get("without_depth_mask", m))
    if "without_depth_mask" in m:
        cols["sized, mask from depth (%)" if sized else "mask from depth (%)"] = col(m)
    return pd.DataFrame(cols).rename(index=lambda g: SHORT.get(g, g)).round(1)


def depth_sentence(rec: ResultRecord) -> str:
    """How well the depth channel gave the hand's distance and what sizing by it and reading the
    mask from it bought, from this run's numbers."""
    nd, dist = rec.metrics.get("without_depth"), rec.metrics.get("distance") or {}
    if nd is None:
        return ("This run did not use the depth channel (`realtime.depth_rescale` and `realtime.depth_segment_m` are "
                "off, or the webcam frames have none).")
    m = rec.metrics
    lo, hi = dist.get("true_factor_range", [float("nan")] * 2)
    read = (f"The depth channel gave the hand's distance within {dist['median_error_pct']:.1f} % (median over "
            f"{dist['frames']} frames; 90 % of them within {dist['p90_error_pct']:.1f} %), where the true distance "
            f"ranged from {lo:.2f} to {hi:.2f} times the training images'. " if dist else "")
    steps = []
    if dist:
        sized = m.get("without_depth_mask", m)
        steps.append(f"{sized['accuracy']:.1f} % with each snapshot sized by its distance "
                     f"({sized['accuracy'] - nd['accuracy']:+.1f} points; novel objects {nd['accuracy_novel']:.1f} -> "
                     f"{sized['accuracy_novel']:.1f} %)")
    if "without_depth_mask" in m:
        base = m["without_depth_mask"] if dist else nd
        steps.append(f"{m['accuracy']:.1f} % with the mask read from the depth as well "
                     f"({m['accuracy'] - base['accuracy']:+.1f} points; novel objects {base['accuracy_novel']:.1f} -> "
                     f"{m['accuracy_novel']:.1f} %)")
    if not steps:
        steps.append(f"{m['accuracy']:.1f} % with it")
    edges = "the edges and GrabCut" if _grabcut(rec) else "the edges"
    return (read + f"The same network scores {nd['accuracy']:.1f} % without the depth channel (every snapshot cut at "
            f"the nominal distance's scale, the mask from {edges}), " + ", and ".join(steps) + ". This "
            f"network was trained for the depth camera (apparent-size jitter of only "
            f"{_jitter(rec)}), so the no-depth column is not what an RGB-only system trained for the distance's "
            f"whole range would get (the *before* row above is RGB-only; the ablation's networks below use the depth "
            f"as this one does). The thesis's webcam had no depth channel: every number of this test that uses it is "
            f"beside the thesis's, not like for like.")


def _jitter(rec: ResultRecord) -> str:
    j = rec.metrics.get("training", {}).get("jitter_scale")
    return f"{j[0]:.2f} to {j[1]:.2f} times" if j else "a few per cent"


def spread_table(rec: ResultRecord) -> pd.DataFrame:
    """The test for every network trained (seeds of initialisation and shuffling, same data)."""
    sd = rec.metrics["seeds"]
    rows = {f"train seed {s}": {"overall (%)": r["accuracy"], "seen (%)": r["accuracy_seen"],
                                "novel (%)": r["accuracy_novel"], **_grip_cols(r["per_grip"])}
            for s, r in zip(sd["train_seeds"], sd["runs"])}
    return pd.DataFrame(rows).T.round(1)


def diagnosis_sentence(rec: ResultRecord) -> str:
    """Where the remaining errors on the novel objects come from, from this run's ceilings."""
    m, c = rec.metrics, rec.metrics["ceilings"]
    return (f"On the novel objects' webcam frames this network gets {m['accuracy_novel']:.1f} %. Cut out by their true "
            f"masks (a perfect segmentation) the same frames give {c['true_mask_novel']:.1f} %, and the same objects' "
            f"clean turntable views {c['novel_turntable_views']:.1f} %: on these objects segmentation costs "
            f"{c['true_mask_novel'] - m['accuracy_novel']:+.1f} points and what the camera still changes (light, "
            f"distance, blur, background) {c['novel_turntable_views'] - c['true_mask_novel']:+.1f}.")


def segmentation_sentence(rec: ResultRecord) -> str:
    """Thin objects before and after, from this run's segmentation table."""
    seg = rec.metrics["segmentation"]
    worst = min((g for g in seg["before"] if g != "all"), key=seg["before"].get)
    return (f"The first pipeline found the object's box in {seg['before']['all']:.1f} % of the test frames, and for "
            f"{SHORT.get(worst, worst)} objects, its worst grip, in {seg['before'][worst]:.1f} %; this pipeline finds "
            f"{seg['after']['all']:.1f} % and {seg['after'][worst]:.1f} %.")


TARGETS = {"overall": 75.0, "novel": 65.0, "every_grip": 50.0}  # the book's goals for the test (not the thesis's)


def target_verdicts(rec: ResultRecord, overall: float = TARGETS["overall"], novel: float = TARGETS["novel"],
                    every_grip: float = TARGETS["every_grip"]) -> list[Verdict]:
    """The book's targets for the real-time test (overall >= 75 %, novel >= 65 %, every grip
    >= 50 %), on the mean over the trained networks and, per grip, on the worst of them."""
    sd = rec.metrics["seeds"]
    n = len(sd["runs"])
    out = [at_least("Overall accuracy", f"this run (mean of {n} networks)", sd["accuracy_mean"], "the target", overall),
           at_least("Novel objects", f"this run (mean of {n} networks)", sd["accuracy_novel_mean"], "the target", novel)]
    worst = min(sd["per_grip_min"], key=sd["per_grip_min"].get)
    out.append(at_least("Every grip", f"the worst grip ({SHORT[worst]}) of the worst network", sd["per_grip_min"][worst],
                        "the target", every_grip))
    return out


NO_OBJECT = "no object"


def _objects_by_id(ds: Any, n_grips: int) -> dict[int, dict[str, Any]]:
    """A synthetic set's objects by id (``meta["objects"]``: family and sides in cm), each with
    its grip for ``n_grips`` grips by the generator's own rule (the meta's ``grip`` is the four
    grips'); empty for a set that does not describe its objects."""
    rule = grip_rule(n_grips)
    out = {}
    for o in (getattr(ds, "meta", None) or {}).get("objects", []):
        sides = (float(o["width_cm"]), float(o["depth_cm"]), float(o["height_cm"]))
        out[int(o["object_id"])] = {"family": str(o["family"]), "largest": max(sides), "smallest": min(sides),
                                    "grip": rule(*sides)}
    return out


def _missed_as(po: dict[str, Any], grip: str) -> tuple[str | None, bool]:
    """What an object's wrong frames were most often: another grip or :data:`NO_OBJECT` (None
    without a miss; on a tie, the tied ones joined by " or "), and whether that is a unique
    answer (False on a tie)."""
    wrong = {g: n for g, n in po["predictions"].items() if g != grip and n}
    if po.get("no_object"):
        wrong[NO_OBJECT] = po["no_object"]
    if not wrong:
        return None, True
    top = max(wrong.values())
    tied = sorted(g for g, n in wrong.items() if n == top)
    return " or ".join(tied) if len(tied) > 1 else tied[0], len(tied) == 1


def _size_gap(o: dict[str, Any], own: list[dict[str, Any]], other: list[dict[str, Any]],
              grip: str, called: str) -> tuple[float, float, str, str] | None:
    """The sizes (largest sides, cm) between which object ``o`` lies with no training object of
    its family: the largest trained one of one grip and the smallest of the other (``own``: its
    grip, ``other``: the grip it was called), with their grips in that order; None where the
    grips' sizes overlap, ``o`` lies outside, or size alone does not decide between the two grips
    (a thin object, or neither grip pinch nor tripod: :func:`~..data.labels.grip_from_dimensions`)."""
    if not own or not other or not {grip, called} & {"pinch", "tripod"}:
        return None
    if any(t["smallest"] < THIN_CM for t in (o, *own, *other)):
        return None
    a, b = [t["largest"] for t in own], [t["largest"] for t in other]
    if max(a) < min(b):
        lo, hi, lo_g, hi_g = max(a), min(b), grip, called
    elif max(b) < min(a):
        lo, hi, lo_g, hi_g = max(b), min(a), called, grip
    else:
        return None
    return (lo, hi, lo_g, hi_g) if lo < o["largest"] < hi else None


def _weak_objects(rec: ResultRecord, library: Any, webcam: Any,
                  train_objects: set[int]) -> tuple[str, list[dict[str, Any]]]:
    """The first network's weakest grip and one row per test object of it (worst share of
    frames right first): frames, frames right, what the misses were, the object's sizes (None
    where the webcam set does not describe it), its family's training objects by grip, and the
    untaught size range it lies in (:func:`_size_gap`)."""
    m = rec.metrics
    per_grip = {g: v for g, v in m["per_grip"].items() if np.isfinite(v)}
    worst = min(per_grip, key=per_grip.get)
    n_grips = len(m.get("classes") or m["per_grip"])
    test, lib = _objects_by_id(webcam, n_grips), _objects_by_id(library, n_grips)
    rows: list[dict[str, Any]] = []
    for oid, po in m["per_object"].items():
        if po["grip"] != worst:
            continue
        frames = sum(po["predictions"].values()) + po["no_object"]
        right = po["predictions"].get(worst, 0)
        called, unique = _missed_as(po, worst)
        o = test.get(int(oid))
        trained: dict[str, list[dict[str, Any]]] = {}
        for t, lo in lib.items():
            if o is not None and t in train_objects and lo["family"] == o["family"]:
                trained.setdefault(lo["grip"], []).append(lo)
        gap = (_size_gap(o, trained.get(worst, []), trained.get(called, []), worst, called)
               if o is not None and unique and called not in (None, NO_OBJECT) else None)
        rows.append({"object": oid, "novel": po["novel"], "frames": frames, "right": right, "called": called, "sizes": o,
                     "trained": trained, "gap": gap})
    rows.sort(key=lambda r: r["right"] / max(1, r["frames"]))
    return worst, rows


def _say(called: str) -> str:
    """:func:`_missed_as`'s answer with each grip's short name (``"pinch or tripod"``)."""
    return " or ".join(SHORT.get(g, g) for g in called.split(" or "))


def _family(name: str) -> str:
    return name.replace("_", " ")


def weakest_grip_objects(rec: ResultRecord, library: Any, webcam: Any, train_objects: set[int]) -> pd.DataFrame:
    """The test objects of the first network's weakest grip (``per_object``), worst first: each
    one's family and largest side, its frames right, what its misses were, and the range of
    largest sides of its family's library objects that trained the network (``train_objects``,
    ids in ``library``; a seen test object is among them), by grip."""
    worst, rows = _weak_objects(rec, library, webcam, train_objects)
    out: dict[str, dict[str, Any]] = {}
    for r in rows:
        o = r["sizes"]
        out[f"{_family(o['family'])} {r['object']}" if o else str(r["object"])] = {
            "novel": r["novel"], "largest side (cm)": round(o["largest"], 2) if o else float("nan"),
            f"{SHORT[worst]} frames right": f"{r['right']} of {r['frames']}",
            "its misses mostly": _say(r["called"]) if r["called"] else "-",
            "its family in training, by grip (largest sides, cm)": "; ".join(
                f"{SHORT.get(g, g)} {min(v):.1f}" + (f" to {max(v):.1f}" if len(v) > 1 else "")
                + f" ({len(v)} object{'s' if len(v) > 1 else ''})"
                for g, v in sorted(((g, [t["largest"] for t in ts]) for g, ts in r["trained"].items()),
                                   key=lambda kv: min(kv[1]))) or ("none" if o else "not described")}
    return pd.DataFrame(out).T


def weakest_grip_sentence(rec: ResultRecord, library: Any, webcam: Any, train_objects: set[int],
                          every_grip: float = TARGETS["every_grip"]) -> str:
    """The objects of the first network's weakest grip with fewer than ``every_grip`` % of
    their frames right (:func:`weakest_grip_objects`), and for each whether its size lies in a
    range that no training object of its family covered, between the two grips it was told
    apart from (:func:`_size_gap`)."""
    worst, rows = _weak_objects(rec, library, webcam, train_objects)
    name = SHORT[worst]
    head = (f"The first network's weakest grip is {name}, {rec.metrics['per_grip'][worst]:.1f} % of its frames right "
            f"(the target for every grip: {every_grip:.0f} %).")
    parts = []
    for r in rows:
        if 100 * r["right"] >= every_grip * r["frames"]:
            continue
        o = r["sizes"]
        text = (f"{_family(o['family'])} {r['object']} ({o['largest']:.2f} cm)" if o else f"object {r['object']}") + (
            f" has {r['right']} of {r['frames']} frames right")
        if r["called"]:
            text += f", its misses mostly {_say(r['called'])}"
        if r["gap"]:
            lo, hi, lo_g, hi_g = r["gap"]
            text += (f"; it lies between the largest {SHORT.get(lo_g, lo_g)} {_family(o['family'])} the network was "
                     f"trained on ({lo:.2f} cm) and the smallest {SHORT.get(hi_g, hi_g)} one ({hi:.2f} cm), so no "
                     f"training object of its family showed where between those sizes the grip changes")
        elif o and not r["trained"].get(worst):
            text += f"; no {_family(o['family'])} with the {name} grip trained the network"
        parts.append(text)
    if not parts:
        return head + f" No {name} object has fewer than {every_grip:.0f} % of its frames right."
    return head + " " + "; ".join(parts) + "."


def class_weight_sentence(rec: ResultRecord) -> str:
    """What weighting the loss by inverse grip frequency changed, from this run's networks trained both
    ways (the same data and seeds); empty where the run trained only one way."""
    if "unweighted" not in rec.metrics:
        return ""
    w, u = rec.metrics["seeds"], rec.metrics["unweighted"]
    worst = min(u["per_grip_min"], key=u["per_grip_min"].get)
    w_worst = min(w["per_grip_min"], key=w["per_grip_min"].get)

    def moved(a: float, b: float) -> str:
        if round(a, 1) == round(b, 1):
            return f"stayed at {a:.1f} %"
        return f"{'rose' if b > a else 'fell'} from {a:.1f} to {b:.1f} %"

    last = ("it is still the weighted networks' worst grip" if w_worst == worst else
            f"the weighted networks' worst grip is {SHORT[w_worst]} ({w['per_grip_min'][w_worst]:.1f} %)")
    return (f"With the loss weighted by the inverse of each grip's frequency in the training set, the mean over "
            f"{len(w['runs'])} networks {moved(u['accuracy_mean'], w['accuracy_mean'])} overall and "
            f"{moved(u['accuracy_novel_mean'], w['accuracy_novel_mean'])} on the novel objects; the unweighted networks' "
            f"worst grip, {SHORT[worst]}, {moved(u['per_grip_min'][worst], w['per_grip_min'][worst])} on the worst network, "
            f"and {last}.")


def before_after_table(rec: ResultRecord) -> pd.DataFrame:
    """The test as first built (clean training images, first pipeline, an unweighted loss)
    beside this run's networks (mean, and the worst per grip; with the same seeds' networks
    trained with an unweighted loss where the run has them) and the targets."""
    b, sd = rec.metrics["before"], rec.metrics["seeds"]
    cols = ["overall (%)", "seen (%)", "novel (%)"] + [f"{SHORT[g]} (%)" for g in b["per_grip"]]

    def now(r: dict[str, Any]) -> list[float]:
        return [r["accuracy_mean"], r["accuracy_seen_mean"], r["accuracy_novel_mean"], *r["per_grip_min"].values()]

    weighted = rec.metrics.get("training", {}).get("class_weights", False)
    rows = {"before (first pipeline, clean training images, unweighted loss)":
            [b["accuracy"], b["accuracy_seen"], b["accuracy_novel"], *b["per_grip"].values()]}
    if "unweighted" in rec.metrics:
        rows[f"now, unweighted loss (mean of {len(rec.metrics['unweighted']['runs'])} networks; per grip the worst)"] = \
            now(rec.metrics["unweighted"])
    rows[f"now{', grip-weighted loss' if weighted else ''} (mean of {len(sd['runs'])} networks; per grip the worst)"] = \
        now(sd)
    rows["target"] = [TARGETS["overall"], None, TARGETS["novel"]] + [TARGETS["every_grip"]] * len(b["per_grip"])
    return pd.DataFrame(rows, index=cols).T.round(1)


def grips_table(rec4: ResultRecord, rec5: ResultRecord) -> pd.DataFrame:
    """The real-time test with four grips beside five (lateral added)."""
    rows = {}
    for name, r in (("4 grips (the thesis)", rec4), ("5 grips (with lateral)", rec5)):
        m = r.metrics
        rows[name] = {"overall (%)": m["accuracy"], "seen (%)": m["accuracy_seen"], "novel (%)": m["accuracy_novel"],
                      "chance: commonest grip (%)": m["chance"], **_grip_cols(m["per_grip"])}
    return pd.DataFrame(rows).T.round(1)


PHOTO_MARGIN = 10.0  # the book's goal on real photographs: the majority class beaten by this many points


def photo_table(recs: dict[str, ResultRecord]) -> pd.DataFrame:
    """One row per training variant (``realtime`` records that scored real photographs): what it
    was trained on, the three-grip accuracy of the seed-0 network on the photos with the mean and
    range over its networks, per-grip recall, how many of the three grips it predicted, the
    majority-class level, and the same network on the synthetic webcam test and on the real
    set's held-out objects; then two chance rows: always the commonest grip, and guessing grips
    in the photos' own proportions (each grip's expected recall is its share)."""
    rows = {}
    for name, r in recs.items():
        m, ph = r.metrics, r.metrics["photos"]
        accs = [run["photos"]["accuracy"] for run in m["seeds"]["runs"]]
        rows[name] = {"trained on": m["training"].get("library", "synthetic-turntable"),
                      "photos (%)": ph["accuracy"], "networks": len(accs),
                      "mean over networks (%)": float(np.mean(accs)), "range (points)": float(np.ptp(accs)),
                      **{f"{g} recall (%)": v for g, v in ph["per_grip"].items()},
                      "grips predicted": ph["grips_predicted"], "majority (%)": ph["majority"]["accuracy"],
                      "synthetic webcam test (%)": m["accuracy"],
                      "held-out real objects (%)": m.get("real_held_out", {}).get("accuracy", np.nan)}
    if recs:  # what learning nothing gets, on the same photos
        ph = next(iter(recs.values())).metrics["photos"]
        share, maj = ph["share"], ph["majority"]["grip"]
        rows[f"chance: always {maj}"] = {"photos (%)": share[maj], **{f"{g} recall (%)": 100.0 * (g == maj)
                                                                       for g in share}, "grips predicted": 1}
        rows["chance: guessing in the photos' proportions"] = {
            "photos (%)": float(sum(v * v for v in share.values()) / 100), **{f"{g} recall (%)": v for g, v in share.items()}}
    return pd.DataFrame(rows).T.infer_objects().round(1)


def best_photo_variant(recs: dict[str, ResultRecord]) -> str:
    """The variant whose seed-0 network scores best on the photos (ties: the earlier one).  It is
    chosen on the same photos it is scored on, so its number is an optimistic one."""
    return max(recs, key=lambda k: recs[k].metrics["photos"]["accuracy"])


def photo_verdicts(recs: dict[str, ResultRecord], margin: float = PHOTO_MARGIN) -> list[Verdict]:
    """The book's goal on real photographs, for every variant: the majority class beaten by
    ``margin`` points, and every one of the three grips predicted at least once."""
    out = []
    for name, r in recs.items():
        ph = r.metrics["photos"]
        maj = ph["majority"]
        out.append(at_least(f"'{name}' beats always answering {maj['grip']} by {margin:g} points",
                            f"{ph['photos']} {ph['dataset']} photos", ph["accuracy"],
                            f"the majority class + {margin:g}", maj["accuracy"] + margin))
        out.append(Verdict(f"'{name}' predicts every one of the three grips", ph["grips_predicted"] == 3,
                           "predicted " + ", ".join(f"{g} {ph['predicted'][g]}" for g in ph["labels"])
                           + f" times ({ph['grips_predicted']} of the 3 grips).",
                           {g: float(ph["predicted"][g]) for g in ph["labels"]}))
    return out


def segmentation_on_photos(ph: dict) -> str:
    """Whether the snapshot pipeline's boxes land on the photos' labelled objects."""
    n, found, on = ph["photos"], ph["photos"] - ph["no_object_found"], ph.get("boxes_on_object")
    if on is None:
        return f"The snapshot pipeline found an object in {found} of the {n} photographs (no grasp rectangles to check it)."
    share = 100 * on / n
    verdict = ("segmentation transfers" if share >= 90 else "segmentation partly transfers" if share >= 50
               else "segmentation does not transfer")
    return (f"The snapshot pipeline found an object in {found} of the {n} photographs, and its box holds one of the "
            f"labelled object's grasp rectangles in {on} ({share:.0f} %): {verdict}.")


def photo_sentence(recs: dict[str, ResultRecord]) -> str:
    """What transfers to real photographs and what does not, read off this run's records."""
    best = best_photo_variant(recs)
    ph = recs[best].metrics["photos"]
    cm = np.array(ph["confusion"]["counts"])[:, :3]
    rows, cols = ph["confusion"]["rows"], ph["confusion"]["columns"]
    off = cm - np.diag(np.diag(cm))
    recall = ph["per_grip"]
    weakest = min(recall, key=lambda g: recall[g])
    gap = ph["accuracy"] - ph["majority"]["accuracy"]
    text = (segmentation_on_photos(ph) + f" The grip {'does not transfer as far' if gap < PHOTO_MARGIN else 'transfers'}"
            f": the best variant (chosen on these photos), '{best}', gets {ph['accuracy']:.1f} % where always answering "
            f"{ph['majority']['grip']} gets {ph['majority']['accuracy']:.1f} % ({gap:+.1f} points); its weakest grip "
            f"is {weakest} ({recall[weakest]:.1f} % recall)")
    if off.sum():
        i, j = np.unravel_index(int(np.argmax(off)), off.shape)
        text += f", and its most common mistake is calling {rows[i]} photos {cols[j]} ({int(off[i, j])} of {int(cm[i].sum())})"
    return text + "."


def size_sentence(rec: ResultRecord) -> str:
    """The objects' apparent size on the photos against the webcam test's, from one record."""
    ph = rec.metrics["photos"]
    a, b = ph["median_box_px"], ph.get("webcam_median_box_px", float("nan"))
    if not (np.isfinite(a) and np.isfinite(b)):
        return "The boxes' sizes were not measured."
    ratio = max(a, b) / min(a, b)
    how = ("about as large as" if ratio < 1.1 else
           f"{ratio:.1f} times {'smaller' if a < b else 'larger'} than")
    return (f"Resized to the webcam frame, the photos' snapshot boxes have a median longest side of {a:.0f} px, the "
            f"webcam test objects' boxes {b:.0f} px: the photographed objects look {how} the ones the network is "
            "tested on.")


def scale_table(sweep: dict[str, dict[float, dict]]) -> pd.DataFrame:
    """Accuracy on the photos per variant (rows) and photo scale (columns), from
    :func:`~visgrasp_lite.realtime.photos.scale_sweep`."""
    return pd.DataFrame({name: {f"x{z:g}": v["accuracy"] for z, v in by.items()} for name, by in sweep.items()}).T.round(1)


def in_domain_table(ref: dict[str, Any]) -> pd.DataFrame:
    """One row per setting (crop size, regularisation) of
    :func:`~visgrasp_lite.realtime.photos.in_domain_reference`: leave-one-object-out accuracy,
    per-grip recall and the grips predicted, with the majority class beside."""
    return _settings_table(ref, lambda v: f"{v['size']} px, C = {v['C']:g}")


def _settings_table(ref: dict[str, Any], name: Any) -> pd.DataFrame:
    """One row per setting of a photo reference (``name(setting)`` its label): accuracy,
    per-grip recall and the grips predicted, with the majority class beside."""
    rows = {name(v): {"photos (%)": v["accuracy"], **{f"{g} recall (%)": r for g, r in v["per_grip"].items()},
                      **{f"predicted {g}": n for g, n in v["predicted"].items()}}
            for v in ref.get("settings", {}).values()}
    rows["majority class"] = {"photos (%)": ref.get("majority", np.nan)}
    return pd.DataFrame(rows).T.infer_objects().round(1)


def in_domain_sentence(ref: dict[str, Any], recs: dict[str, ResultRecord], margin: float = PHOTO_MARGIN) -> str:
    """How far the photos' labels can be learnt from the objects' looks on this set (the
    in-domain reference's settings against the book's goal), beside the best training variant
    of the real-time network, from this run's numbers."""
    if "settings" not in ref:
        return f"The in-domain reference was not computed: {ref.get('skipped', 'no photos')}."
    goal = ref["majority"] + margin
    n = len(ref["settings"])
    best = best_photo_variant(recs) if recs else None
    head = (f"Trained on this camera's photos of the other objects ({ref['objects']} objects, {ref['photos']} photos, "
            f"each photo predicted by a model that never saw its object), ImageNet features and a logistic regression "
            f"get {fmt(ref['min_accuracy'], '')} to {fmt(ref['best_accuracy'])} over {n} setting(s), against the majority "
            f"class's {fmt(ref['majority'])} and the goal of {fmt(goal)}: ")
    if ref["best_accuracy"] >= goal:
        verdict = (f"the best setting ({ref['best']}, chosen on these photos, so optimistic) reaches the goal: the labels "
                   f"can be learnt from photos like these, and what the real-time network lacks is such training photos")
    else:
        verdict = ("no setting reaches the goal, not even the best one chosen on these photos: on this subset the goal "
                   "asks more of the objects' looks than a learner that sees photos like the test's gets from them")
    tail = (f"; the real-time network's best variant ({best}), trained on other images, gets "
            f"{fmt(recs[best].metrics['photos']['accuracy'])}." if best else ".")
    return head + verdict + tail


def library_table(ref: dict[str, Any]) -> pd.DataFrame:
    """One row per crop size and background of
    :func:`~visgrasp_lite.realtime.photos.library_reference`: accuracy on the photos, per-grip
    recall and the grips predicted, with the majority class beside."""
    return _settings_table(ref, lambda v: f"{v['size']} px, {v['background']}")


def goal_shortfall(accuracy: float, predicted: dict[str, int], goal: float) -> str | None:
    """What keeps a classifier on the photos from the book's goal (``accuracy`` at least
    ``goal`` with each of the three grips predicted at least once): None when nothing does."""
    if not accuracy >= goal:
        return f"{fmt(accuracy)} is below the goal"
    missing = [g for g in GRIPS3 if not predicted.get(g, 0)]
    return f"it never predicts {' or '.join(missing)}" if missing else None


def library_sentence(ref: dict[str, Any], recs: dict[str, ResultRecord], margin: float = PHOTO_MARGIN) -> str:
    """Whether a logistic regression on frozen ImageNet features, learnt from the real library
    (:func:`~visgrasp_lite.realtime.photos.library_reference`), reaches the book's goal on the
    photos (the majority class + ``margin``, every grip predicted) or beats the small CNN trained
    on the same library alone (the record in ``recs`` whose training library is the reference's),
    from this run's numbers."""
    if "settings" not in ref:
        return f"The library reference was not computed: {ref.get('skipped', 'no photos')}."
    goal = ref["majority"] + margin
    best = ref["settings"][ref["best"]]
    same = [k for k, r in recs.items() if r.metrics.get("training", {}).get("library") == ref["library"]]
    cnn = recs[same[0]].metrics["photos"]["accuracy"] if same else None
    cnn_short = goal_shortfall(cnn, recs[same[0]].metrics["photos"].get("predicted", {}), goal) if same else ""
    short = goal_shortfall(ref["best_accuracy"], best["predicted"], goal)

    def shares(d: dict[str, float]) -> str:
        return ", ".join(f"{g} {v:.0f} %" for g, v in d.items())

    text = (f"Learnt from {ref['library_images']} {ref['library']} images of {ref['library_objects']} objects (their "
            f"grips {shares(ref['library_share'])}; the photos' {shares(ref['photo_share'])}), a logistic regression on "
            f"frozen ImageNet features (one C) gets {fmt(ref['min_accuracy'], '')} to {fmt(ref['best_accuracy'])} on the "
            f"{ref['photos']} photos over {len(ref['settings'])} setting(s), the best chosen on these photos, against the "
            f"majority class's {fmt(ref['majority'])} and the book's goal of {fmt(goal)}")
    if cnn is not None:
        text += f"; the small CNN trained on the same library ('{same[0]}') gets {fmt(cnn)}"
    if short is None:
        if cnn_short is None:
            return text + ": its best setting reaches the goal, as the small CNN does."
        return text + (": its best setting reaches the goal, so a pretrained backbone carries the library's grips to "
                       "these photos" + (" where the small CNN does not." if cnn is not None else "."))
    if cnn is not None and ref["best_accuracy"] > cnn:
        return text + (f": its best setting beats the small CNN but not the goal ({short}): a pretrained backbone "
                       "carries the library's grips somewhat further, not far enough.")
    if cnn is not None:
        return text + (": even its best setting stays at or below the small CNN, so this read-out of a pretrained "
                       "backbone does not carry the library's grips to these photos any better.")
    return text + f": its best setting does not reach the goal ({short})."


def finetune_table(metrics: dict[str, Any]) -> pd.DataFrame:
    """One row per epoch of the ``realtime-finetune`` record's fine-tuned backbone: its training
    loss, accuracy on the photos with a snapshot box, per-grip recall and the grips predicted;
    then the small CNN trained on the same library and the majority class, on the same photos."""
    ref, cnn = metrics["finetuned"], metrics["small_cnn"]
    rows = {f"epoch {c['epoch']}": {"loss": loss, "photos (%)": c["accuracy"],
                                    **{f"{g} recall (%)": r for g, r in c["per_grip"].items()},
                                    **{f"predicted {g}": n for g, n in c["predicted"].items()}}
            for c, loss in zip(ref.get("curve", []), ref.get("loss", []))}
    if "accuracy" in cnn:
        rows["small CNN, same library"] = {"photos (%)": cnn["accuracy"],
                                           **{f"{g} recall (%)": r for g, r in cnn["per_grip"].items()},
                                           **{f"predicted {g}": n for g, n in cnn["predicted"].items()}}
    rows["majority class"] = {"photos (%)": ref.get("majority", np.nan)}
    return pd.DataFrame(rows).T.infer_objects().round(1)


def finetune_sentence(metrics: dict[str, Any], margin: float = PHOTO_MARGIN) -> str:
    """Whether the ImageNet backbone fine-tuned on a real library (the ``realtime-finetune``
    record's metrics) reaches the book's goal on the photos after its last epoch (the majority
    class + ``margin``, every grip predicted, :func:`goal_shortfall`), or beats the small CNN
    trained on the same library (in the same record, on the same photos), from the record's
    numbers."""
    ref, cnn = metrics["finetuned"], metrics["small_cnn"]
    if "final" not in ref:
        return f"The fine-tuned backbone was not trained: {ref.get('skipped', 'no photos')}."
    goal, fin = ref["majority"] + margin, ref["final"]
    accs = [c["accuracy"] for c in ref["curve"]]
    recall = ", ".join(f"{g} {fmt(v, '')}" for g, v in fin["per_grip"].items())
    text = (f"Fine-tuned for {ref['epochs']} epoch(s) on {ref['trained_images']} cut-outs of {ref['library_images']} "
            f"{ref['library']} images of {ref['library_objects']} objects at {ref['size']} px, the ImageNet backbone gets "
            f"{fmt(fin['accuracy'])} on the {ref['photos']} photos after its last epoch (recall {recall} %), "
            f"{fmt(min(accs), '')} to {fmt(max(accs))} over its epochs (the best, epoch {ref['best_epoch']}, chosen on "
            f"these photos), against the majority class's {fmt(ref['majority'])}, the book's goal of {fmt(goal)} and "
            f"the small CNN trained on the same library's {fmt(cnn['accuracy'])} on the same photos")
    short = goal_shortfall(fin["accuracy"], fin["predicted"], goal)
    if short is None:
        if goal_shortfall(cnn["accuracy"], cnn["predicted"], goal) is None:
            return text + ": after its last epoch it reaches the goal, as the small CNN does."
        return text + (": after its last epoch it reaches the goal, so fine-tuning carries the library's grips to "
                       "these photos where the small CNN does not.")
    if fin["accuracy"] > cnn["accuracy"]:
        return text + (f": after its last epoch it beats the small CNN by {fin['accuracy'] - cnn['accuracy']:.1f} "
                       f"points but not the goal ({short}): fine-tuning carries the library's grips somewhat further, "
                       "not far enough.")
    return text + (": after its last epoch it stays at or below the small CNN, so fine-tuning the pretrained network on "
                   "the library does not carry its grips to these photos any better than the small CNN does.")
