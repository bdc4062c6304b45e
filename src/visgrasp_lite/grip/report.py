"""Tables and verdicts of the grip-classification chapters, built from results records.

Every function takes a :class:`~visgrasp_lite.results.ResultRecord` of ``cnn-cv``,
``sift-vs-cnn`` or ``transfer`` and returns a pandas DataFrame, a list of
:class:`~visgrasp_lite.verdicts.Verdict` or a sentence computed from the record's numbers.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..config import CNNConfig
from ..data.labels import GRIPS4, SHORT
from ..models.cnn import TABLE33_CODES
from ..results import ResultRecord
from ..verdicts import Verdict, beyond_spread, fmt, higher, significant
from .protocol import network
from .thesis import (COIL_CHANCE, LATENCY_MS, MAIN_ARCHS, SIFT_METHODS, T33_BOC, T33_OBJECT_RECOGNITION, T33_ORDER,
                     T33_WOC, TRANSFER_METHODS)


def _acc(m: dict, cv: str) -> float | None:
    return m.get(cv, {}).get("accuracy_mean")


# ----------------------------------------------------------------------------- chapter 02: cnn-cv


def architecture_table(dataset: str, cnn: CNNConfig, in_shape: tuple[int, int]) -> pd.DataFrame:
    """The layers and parameter count of every Table 3.3 variant as built for ``dataset``."""
    rows = []
    for code in TABLE33_CODES:
        m = network(code, dataset, cnn, in_shape, len(GRIPS4))
        rows.append({"code": code, "filters": m.features[0].out_channels,
                     "layers": " -> ".join(type(layer).__name__ for layer in m.features),
                     "parameters": sum(p.numel() for p in m.parameters())})
    return pd.DataFrame(rows).set_index("code")


MAIN_KEYS = ("pooled.woc.accuracy_mean", "pooled.boc.accuracy_mean", "11RMN.woc.accuracy_mean",
             "11RMN.boc.accuracy_mean", "11RMN.mean_woc_boc", "21RMN.woc.accuracy_mean", "21RMN.boc.accuracy_mean",
             "21RMN.mean_woc_boc", "anova.cv.F", "anova.cv.p", "anova.layers.F", "anova.layers.p",
             "paired_t_boc.t", "paired_t_boc.p", "21RMN.latency_ms.preprocess", "21RMN.latency_ms.features",
             "21RMN.latency_ms.classify")


def stability_table(rec: ResultRecord) -> pd.DataFrame:
    """The two spreads of the stability analysis (3.3.3), in points, per network and CV type."""
    m = rec.metrics
    return pd.DataFrame({f"{cv.upper()} {layers}": {"s.d. across selection": m[code][cv]["std_across_selection"],
                                                     "s.d. across initialisation": m[code][cv]["std_across_init"]}
                         for cv in ("woc", "boc") for layers, code in MAIN_ARCHS.items()}).T.round(2)


def chance_table(rec: ResultRecord, code: str = "21RMN") -> pd.DataFrame:
    """Chance levels of each grip (Table 3.2: the grip's share of the test objects, mean over
    folds) beside the thesis's Table 3.2 (on COIL-100, whatever the record's set) and one
    network's BOC accuracy per grip."""
    m = rec.metrics
    return pd.DataFrame({"chance WOC": m["chance"]["woc"], "chance WOC (thesis, COIL-100)": COIL_CHANCE["woc"],
                         "chance BOC": m["chance"]["boc"], "chance BOC (thesis, COIL-100)": COIL_CHANCE["boc"],
                         f"BOC {code}": m[code]["boc"]["per_class"]}).round(1)



def grips_table(rec4: ResultRecord, rec5: ResultRecord) -> pd.DataFrame:
    """WOC and BOC of the two main networks with four grips beside five (lateral added), with
    the chance level of each: the largest of the per-grip chance levels (each a grip's share of
    the test objects, mean over folds)."""
    rows = {}
    for name, r in (("4 grips (the thesis)", rec4), ("5 grips (with lateral)", rec5)):
        m = r.metrics
        row = {f"{cv.upper()} {layers}": m[code][cv]["accuracy_mean"] for cv in ("woc", "boc")
               for layers, code in (("1-layer", "11RMN"), ("2-layer", "21RMN"))}
        row.update({f"chance {cv.upper()}": max(m["chance"][cv].values()) for cv in ("woc", "boc")})
        row["lateral, BOC 2-layer"] = m["21RMN"]["boc"]["per_class"].get("lateral", float("nan"))
        rows[name] = row
    return pd.DataFrame(rows).T.round(1)


def table33(rec: ResultRecord) -> pd.DataFrame:
    """Table 3.3: object recognition, WOC and BOC (overall and per grip) of every variant, all
    under the same protocol (the main networks are rerun with the variants' budget for it), with
    the thesis's object-recognition column beside (Table 3.3 is on COIL-100: the column says so
    whatever the record's set; :func:`table33_grips` sets the per-grip cells beside the thesis's)."""
    rows = []
    for code in TABLE33_CODES:
        mm = rec.metrics.get(code)
        if mm is None or "table33" not in mm:
            continue
        t = mm["table33"]
        rows.append({"code": code, "folds x inits, epochs": f"{t['protocol']['folds']} x {t['protocol']['inits']}, "
                                                            f"{t['protocol']['epochs']}",
                     "object rec. (thesis, COIL-100)": T33_OBJECT_RECOGNITION[code],
                     "object rec.": t["object_recognition"]["accuracy_mean"],
                     "WOC": t["woc"]["accuracy_mean"], "BOC": t["boc"]["accuracy_mean"],
                     **{f"BOC {SHORT[g]}": t["boc"]["per_class"][g] for g in GRIPS4},
                     "ms/image (features + classify)": mm["latency_ms"]["features"] + mm["latency_ms"]["classify"]})
    return pd.DataFrame(rows).set_index("code").round(2)


def table33_grips(rec: ResultRecord) -> pd.DataFrame:
    """Table 3.3's per-grip cells: each variant's WOC and BOC accuracy per grip under the
    table's protocol, beside the thesis's (on COIL-100, whatever the record's set)."""
    rows = []
    for code in TABLE33_CODES:
        mm = rec.metrics.get(code)
        if mm is None or "table33" not in mm:
            continue
        for cv, th in (("woc", T33_WOC[code]), ("boc", T33_BOC[code])):
            ours, theirs = mm["table33"][cv].get("per_class", {}), dict(zip(T33_ORDER, th))
            row: dict = {"code": code, "CV": cv.upper()}
            for g in GRIPS4:
                row[f"{SHORT[g]}"] = ours.get(g)
                row[f"{SHORT[g]} (thesis, COIL-100)"] = theirs[g]
            rows.append(row)
    return pd.DataFrame(rows).set_index(["code", "CV"]).round(1)


def cnn_verdicts(rec: ResultRecord) -> list[Verdict]:
    """The thesis's claims about ``cnn-cv``, each decided by this record's numbers: WOC above BOC
    and significantly so; one versus two layers not significant (ANOVA and paired t); tanh
    trailing ReLU (Table 3.3); the thesis's choice, 21RMN, among the best between objects."""
    m = rec.metrics
    out = [higher("Within-object above between-object (3.5.1)", "WOC", m["pooled"]["woc"]["accuracy_mean"],
                  "BOC", m["pooled"]["boc"]["accuracy_mean"])]
    a = m["anova"]
    if "cv" in a:
        out.append(significant("Cross-validation type in the two-way RM-ANOVA", a["cv"]["p"],
                               f"F({a['cv']['df_num']:.0f},{a['cv']['df_den']:.0f}) = {a['cv']['F']:.2f}", expect=True))
        out.append(significant("Number of layers in the two-way RM-ANOVA", a["layers"]["p"],
                               f"F({a['layers']['df_num']:.0f},{a['layers']['df_den']:.0f}) = {a['layers']['F']:.2f}",
                               expect=False))
    else:
        out.append(Verdict("Cross-validation type and number of layers in the two-way RM-ANOVA", None,
                           f"{a.get('note', 'not computed')}."))
    t = m["paired_t_boc"]
    out.append(significant("BOC, one against two layers (post-hoc paired t-test)", t["p"],
                           f"t({t['df']:.0f}) = {t['t']:.2f} (1-layer {fmt(_acc(m['11RMN'], 'boc'))}, "
                           f"2-layer {fmt(_acc(m['21RMN'], 'boc'))})", expect=False))
    t33 = {c: m[c]["table33"] for c in TABLE33_CODES if c in m and "table33" in m[c]}  # one protocol for all
    tanh = [c for c in t33 if c[2] == "T"]
    relu = [c for c in t33 if c[2] == "R"]
    if tanh and relu:
        for cv, label in (("object_recognition", "object recognition"), ("woc", "WOC")):
            out.append(higher(f"ReLU variants above tanh variants in {label} (Table 3.3, all under one protocol)",
                              f"ReLU ({', '.join(relu)}) mean", float(np.mean([_acc(t33[c], cv) for c in relu])),
                              f"tanh ({', '.join(tanh)}) mean", float(np.mean([_acc(t33[c], cv) for c in tanh]))))
    if len(t33) > 2 and "21RMN" in t33:
        best = max(t33, key=lambda c: _acc(t33[c], "boc"))
        ours, top = _acc(t33["21RMN"], "boc"), _acc(t33[best], "boc")
        near = top - ours <= 2.0
        out.append(Verdict("21RMN, the thesis's choice, among the best variants between objects (within 2 points)",
                           near, f"the best BOC variant here is {best} ({fmt(top)}); 21RMN has {fmt(ours)}, "
                                 f"{top - ours:.1f} points behind: {'among the best, as in the thesis' if near else 'not among the best here'}.",
                           {"21RMN": ours, best: top}))
    return out


def latency_sentence(rec: ResultRecord) -> str:
    """The two-layer CNN's one-image times of this run beside the thesis's (3.5.2)."""
    lat, th = rec.metrics["21RMN"]["latency_ms"], LATENCY_MS
    ratio = (th["features"] + th["classify"]) / max(1e-9, lat["features"] + lat["classify"])
    return (f"One image on one CPU thread here: preprocessing {lat['preprocess']:.3f} ms, the CNN's features "
            f"{lat['features']:.3f} ms and its classification {lat['classify']:.3f} ms, {lat['total']:.2f} ms in all. "
            f"The thesis measured {th['features']:.0f} ms of feature extraction and {th['classify']:.0f} ms of "
            f"classification for its two-layer ALOI network in MATLAB (3.5.2), {ratio:.0f} times this run's network "
            f"time.")


# ----------------------------------------------------------------------------- chapter 03: sift-vs-cnn


def sift_table(rec: ResultRecord) -> pd.DataFrame:
    """Accuracy (object recognition, WOC, BOC and BOC per grip) and ms per image of each method."""
    rows = []
    for name in SIFT_METHODS:
        mm = rec.metrics[name]
        rows.append({"method": name, "object rec. (%)": _acc(mm, "object_recognition"),
                     "WOC (%)": _acc(mm, "woc"), "BOC (%)": _acc(mm, "boc"),
                     "BOC s.d. across folds": mm["boc"].get("std_across_selection"),
                     **{f"BOC {SHORT[g]}": mm["per_class"][g] for g in GRIPS4},
                     "features ms/img": mm["ms_per_image"]["features"], "classify ms/img": mm["ms_per_image"]["classify"],
                     "total ms/img": mm["ms_per_image"]["total"]})
    return pd.DataFrame(rows).set_index("method").round(2)


def sift_verdicts(rec: ResultRecord) -> list[Verdict]:
    """The thesis's claims (2.3) that SIFT is too slow, that HOG is faster than SIFT but still
    slower than a learned method, and that hand-made features are weaker than learned ones: the
    times against the CNN's, and the best hand-made method against the best CNN between objects,
    with the spread across folds beside the difference."""
    m = rec.metrics
    sift, hog = m["SIFT-BoVW"]["ms_per_image"]["total"], m["HOG"]["ms_per_image"]["total"]
    cnn = m["CNN 2-layer"]["ms_per_image"]["total"]
    slower = sift > cnn
    slow = Verdict("SIFT with its bag of words slower than the CNN (2.3)", slower,
                   f"dense SIFT with its bag of words takes {sift:.2f} ms per image, preprocessing and the two-layer CNN "
                   f"{cnn:.2f} ms: {times_as_long(sift, cnn)}, "
                   f"{'as in the thesis' if slower else 'unlike the thesis'}.",
                   {"sift_ms": sift, "cnn_ms": cnn, "ratio": sift / max(1e-9, cnn)})
    between = cnn < hog < sift
    hog_v = Verdict("HOG faster than SIFT but still slower than the CNN (2.3)", between,
                    f"HOG takes {hog:.2f} ms per image: against SIFT {times_as_long(hog, sift)}, against the CNN "
                    f"{times_as_long(hog, cnn)}; {'as in the thesis' if between else 'unlike the thesis'}, which "
                    "calls HoG less burdensome than SIFT and still not as efficient as learning-based methods.",
                    {"hog_ms": hog, "sift_ms": sift, "cnn_ms": cnn})
    best_hand = max(("SIFT-BoVW", "HOG"), key=lambda k: _acc(m[k], "boc"))
    best_cnn = max(("CNN 1-layer", "CNN 2-layer"), key=lambda k: _acc(m[k], "boc"))
    weak = higher("Hand-made features weaker than learned ones on novel objects (2.3)", f"the best CNN ({best_cnn}) BOC",
                  _acc(m[best_cnn], "boc"), f"the best hand-made method ({best_hand})", _acc(m[best_hand], "boc"))
    spread = float(np.nanmax([m[best_cnn]["boc"].get("std_across_selection", np.nan),
                              m[best_hand]["boc"].get("std_across_selection", np.nan)]))
    noise = beyond_spread("The gap between the best CNN and the best hand-made method exceeds the spread across folds",
                          _acc(m[best_cnn], "boc") - _acc(m[best_hand], "boc"), spread if np.isfinite(spread) else None,
                          "the larger of the two methods' standard deviations across BOC folds")
    return [slow, hog_v, weak, noise]


def times_as_long(a: float, b: float) -> str:
    """How ``a`` compares with ``b`` in words: "3.2 times as long (...)" or "4.0 times as fast
    (...)", with whether that is an order of magnitude or more."""
    if not (np.isfinite(a) and np.isfinite(b)) or a <= 0 or b <= 0:
        return f"not compared ({a:g} and {b:g} ms)"
    ratio = a / b
    big = max(ratio, 1 / ratio)
    order = "an order of magnitude or more" if big >= 10 else "less than an order of magnitude"
    return f"{ratio:.1f} times as long ({order})" if ratio >= 1 else f"{1 / ratio:.1f} times as fast ({order})"


# ----------------------------------------------------------------------------- chapter 04: transfer


def transfer_table(rec: ResultRecord) -> pd.DataFrame:
    """Table 3.9 beside this run: WOC, BOC and BOC per grip and ms per image of each method,
    then the thesis's rows."""
    rows = []
    for name in TRANSFER_METHODS:
        mm = rec.metrics[name]
        rows.append({"method": name, "WOC (%)": _acc(mm, "woc"), "BOC (%)": _acc(mm, "boc"),
                     **{f"BOC {SHORT[g]}": mm["per_class"][g] for g in GRIPS4}, "ms/image": mm["ms_per_image"]})
    th = rec.thesis.get("EfficientNet-Lite0 fine-tuned")
    if th:
        rows.append({"method": "thesis: ResNet-50 fine-tuned (Table 3.9: seen and unseen test objects)",
                     "BOC (%)": th["boc"]["accuracy_mean"],
                     **{f"BOC {SHORT[g]}": v for g, v in th["per_class"].items()}})
    cnn = rec.thesis.get("CNN 2-layer", {}).get("boc", {}).get("accuracy_mean")
    if cnn is not None:
        rows.append({"method": "thesis: two-layer CNN", "BOC (%)": cnn})
    return pd.DataFrame(rows).set_index("method").round(2)


def transfer_verdicts(rec: ResultRecord) -> list[Verdict]:
    """The thesis's conclusion (3.6.2): the pretrained network does not beat the small CNN
    between objects; and this book's control: does depth alone (ResNet-18 from random weights)?
    Each network is compared with the CNN on the same folds: the probe on all BOC folds, the
    fine-tuned and scratch networks on the first folds they were trained on."""
    m = rec.metrics
    nf = m["protocol"]["finetune_folds"]
    cnn_all, cnn_ft = _acc(m["CNN 2-layer"], "boc"), m["CNN 2-layer"]["boc_on_finetune_folds"]
    folds = f"the two-layer CNN on the same {nf} fold{'s' if nf > 1 else ''}"
    return [higher("The pretrained network, as a linear probe, does not beat the two-layer CNN between objects "
                   "(this book's addition to 3.6: the thesis only fine-tuned)",
                   f"probe BOC ({m['protocol']['probe_folds']} folds)", _acc(m[TRANSFER_METHODS[0]], "boc"),
                   "the two-layer CNN on the same folds", cnn_all, expect=False, ours=True),
            higher("The pretrained network, fine-tuned, does not beat the two-layer CNN between objects (3.6.2)",
                   "fine-tuned BOC", _acc(m[TRANSFER_METHODS[1]], "boc"), folds, cnn_ft, expect=False),
            higher("A deep network from random weights does not beat the two-layer CNN (this book's control)",
                   "ResNet-18 from scratch BOC", _acc(m[TRANSFER_METHODS[2]], "boc"), folds, cnn_ft,
                   expect=False, ours=True)]


def transfer_protocol_sentence(rec: ResultRecord) -> str:
    """How much of the thesis's transfer protocol this run ran."""
    p = rec.metrics["protocol"]
    return (f"Probe on {p['probe_folds']} BOC folds at {p['image_size']} px; fine-tuning and scratch training on "
            f"{p['finetune_folds']} fold(s), {p['finetune_epochs']} epoch(s), every {p['view_step']}th training view, "
            f"ResNet-18 at {p['scratch_size']} px" + ("." if p["finetune_woc"] else
                                                      "; deep networks on between-object folds only."))


def sift_time_sentence(rec: ResultRecord) -> str:
    """What dense SIFT costs here, per image and per stage."""
    t = rec.metrics["SIFT-BoVW"]["ms_per_image"]
    return (f"Dense SIFT costs {t['features']:.1f} ms per image here and its bag-of-words classification "
            f"{t['classify']:.2f} ms (one image, one thread, at the dataset's resolution).")

