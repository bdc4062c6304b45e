"""Tables and verdicts of the grasp-detection chapter, built from ``fcrn`` and ``fcrn-recipe``
records."""

from __future__ import annotations

from typing import Sequence

import pandas as pd

from ..results import ResultRecord
from ..verdicts import Verdict, higher
from . import thesis


SPLIT_NAMES = {"image": "image-wise", "object": "object-wise", "shape": "between-shape"}
PEER = "GG-CNN"


def _cells(rec: ResultRecord) -> dict[str, dict]:
    """The FCRN cells of a record: split -> {"M1": ..., "M5": ...} (the peer's cells left out)."""
    return {k: {mm: v for mm, v in c.items() if mm.startswith("M")} for k, c in rec.metrics.items()
            if k in SPLIT_NAMES}


def _top(cell: dict | None) -> str | None:
    if not cell:
        return None
    sd = cell.get("accuracy_top_std")
    return f"{cell['accuracy_top']:.1f}" + (f" ± {sd:.1f}" if sd is not None else "")


def table41(rec: ResultRecord) -> pd.DataFrame:
    """Table 4.1 as the thesis lays it out: one row per method, the top-ranked grasp's success
    (mean ± s.d. over the folds) per split, the thesis's FCRN beside ours, and GG-CNN rerun
    here on the same crops and folds."""
    rows = []
    splits = [k for k in SPLIT_NAMES if k in rec.metrics]
    hyps = sorted({int(mm[1:]) for k in splits for mm in _cells(rec)[k]})
    for m in hyps:
        row: dict = {"method": f"FCRN, M = {m} (this run)"}
        th: dict = {"method": f"FCRN, M = {m} (thesis, Cornell)"}
        for k in splits:
            row[SPLIT_NAMES[k]] = _top(_cells(rec)[k].get(f"M{m}"))
            th[SPLIT_NAMES[k]] = thesis.T41[k].get(f"M{m}")
        rows += [row, th]
    if any(PEER in rec.metrics[k] for k in splits):
        rows.append({"method": "GG-CNN (rerun here, same crops and folds)",
                     **{SPLIT_NAMES[k]: _top(rec.metrics[k].get(PEER)) for k in splits}})
    folds = {SPLIT_NAMES[k]: next(iter(_cells(rec)[k].values()))["folds"] for k in splits}
    rows.append({"method": "folds evaluated", **folds})
    return pd.DataFrame(rows).set_index("method")


def _images(rec: ResultRecord) -> int:
    return int(rec.metrics["protocol"]["images"])


def _setup(rec: ResultRecord) -> str:
    """A run's data and recipe in a few words: "540 scenes, batch 8, lr 0.002, 16 epochs"."""
    p = rec.metrics["protocol"]
    return f"{_images(rec)} scenes, batch {p['batch_size']}, lr {p['lr']:g}, {p['epochs']} epochs"


def scaling_table(base: ResultRecord, more: ResultRecord) -> pd.DataFrame:
    """Top-ranked accuracy (and any right, M > 1) per split and M of a run and of a run on more
    scenes with its own recipe (``fcrn --param scene_views=... batch_size=...``), with the
    thesis beside: what more data of the same objects, trained for it, buys.  The columns name
    each run's scenes and recipe."""
    a, b = _setup(base), _setup(more)
    if a == b:
        raise ValueError(f"both runs have the same scenes and recipe ({a}): nothing to compare")
    rows = []
    cb, cm = _cells(base), _cells(more)
    for k in SPLIT_NAMES:
        for mm in sorted(set(cb.get(k, {})) & set(cm.get(k, {})), key=lambda x: int(x[1:])):
            rows.append({"split": SPLIT_NAMES[k], "M": int(mm[1:]),
                         f"top: {a}": cb[k][mm]["accuracy_top"], f"top: {b}": cm[k][mm]["accuracy_top"],
                         "top (thesis, Cornell)": thesis.T41[k].get(mm),
                         f"any right: {a}": cb[k][mm]["accuracy_upper"] if mm != "M1" else None,
                         f"any right: {b}": cm[k][mm]["accuracy_upper"] if mm != "M1" else None})
    return pd.DataFrame(rows).set_index(["split", "M"]).round(1)


def scaling_verdicts(base: ResultRecord, more: ResultRecord, target: float = 75.0) -> list[Verdict]:
    """Per split present in both: the run on more scenes (with its recipe) lifts M = 1 (this
    book's expectation: the networks are short of data), and, image-wise, whether its M = 1
    reaches ``target`` % (the book's goal on the way to the thesis's 83.3 %)."""
    out = []
    a, b = _setup(base), _setup(more)
    cb, cm = _cells(base), _cells(more)
    for k in SPLIT_NAMES:
        if "M1" in cb.get(k, {}) and "M1" in cm.get(k, {}):
            out.append(higher(f"{SPLIT_NAMES[k]}, M = 1: {_images(more)} scenes beat {_images(base)} (each with "
                              "its recipe)", b, cm[k]["M1"]["accuracy_top"], a, cb[k]["M1"]["accuracy_top"], ours=True))
    if "M1" in cm.get("image", {}):
        out.append(higher(f"image-wise, M = 1 on {_images(more)} scenes reaches {target:g} % (Table 4.1: "
                          f"{thesis.T41['image']['M1']} % on Cornell)", b, cm["image"]["M1"]["accuracy_top"],
                          f"{target:g} %", target, margin=-1e-9, ours=True))
    return out


def scaling_curve(records: Sequence[ResultRecord | None]) -> pd.DataFrame:
    """The image-wise top accuracy of M = 1 and M = 5 (with the spread over the folds) and M = 5's
    any-right against the number of scenes, one row per ``fast`` record that has the image-wise
    split (this build's grid and the named runs on more scenes; others, and None, are left out),
    with each run's batch and epochs; sorted by the number of scenes."""
    rows = []
    for r in records:
        if r is None or r.profile != "fast" or "image" not in r.metrics:
            continue
        cells, proto = r.metrics["image"], r.metrics["protocol"]
        rows.append({"scenes": proto["images"], "batch": proto["batch_size"], "epochs": proto["epochs"],
                     "M = 1 top": cells["M1"]["accuracy_top"], "M = 1 s.d.": cells["M1"]["accuracy_top_std"],
                     "M = 5 top": cells["M5"]["accuracy_top"], "M = 5 s.d.": cells["M5"]["accuracy_top_std"],
                     "M = 5 any right": cells["M5"]["accuracy_upper"]})
    columns = ["scenes", "batch", "epochs", "M = 1 top", "M = 1 s.d.", "M = 5 top", "M = 5 s.d.", "M = 5 any right"]
    return pd.DataFrame(rows, columns=columns).sort_values("scenes").set_index("scenes")


def diminishing_verdict(curve: pd.DataFrame) -> Verdict | None:
    """Whether the second step of :func:`scaling_curve` (a quadrupling of the scenes, in the
    book's runs) buys M = 1 fewer points than the first: this book's reading of the curve, not a
    thesis claim.  None unless the curve has exactly three runs."""
    if len(curve) != 3:
        return None
    gains = curve["M = 1 top"].diff().dropna()
    n = [int(v) for v in curve.index]
    return higher(f"Returns diminish: going from {n[1]} to {n[2]} scenes buys M = 1 fewer points than going from "
                  f"{n[0]} to {n[1]} (this book's reading of the curve)", "the first step", float(gains.iloc[0]),
                  "the second", float(gains.iloc[1]), unit=" points", ours=True)


def family_table(records: dict[str, ResultRecord | None], split: str = "image") -> pd.DataFrame:
    """Where ``split``'s accuracy is lost, per shape family (rows, the hardest for M = 1 first):
    for each labelled record that has the split's per-family results, M = 1's top-ranked
    accuracy and the largest M's top and any-right; then, from the first such record, the share
    of M = 1's top maps that decode to no rectangle, the ground truths per image and the largest
    ground truth's median opening and plate (crop pixels: the rectangle M = 1 is trained on)."""
    have = {name: r for name, r in records.items() if r is not None and "per_family" in
            r.metrics.get(split, {}).get("M1", {})}
    if not have:
        return pd.DataFrame()
    cols: dict[str, dict[str, float]] = {}
    for name, r in have.items():
        cells = _cells(r)[split]
        multi = max(cells, key=lambda mm: int(mm[1:]))
        cols[f"M = 1 top: {name}"] = {f: v["accuracy_top"] for f, v in cells["M1"]["per_family"].items()}
        if multi != "M1" and "per_family" in cells[multi]:
            cols[f"M = {multi[1:]} top: {name}"] = {f: v["accuracy_top"] for f, v in cells[multi]["per_family"].items()}
            cols[f"M = {multi[1:]} any right: {name}"] = {f: v["accuracy_upper"]
                                                          for f, v in cells[multi]["per_family"].items()}
    first = _cells(next(iter(have.values())))[split]["M1"]["per_family"]
    for key, label in (("top_deformed", "M = 1 top map deformed (%)"), ("ground_truths", "ground truths per image"),
                       ("opening_px", "largest GT opening (crop px)"), ("plate_px", "largest GT plate (crop px)"),
                       ("images", "test images")):
        cols[label] = {f: v[key] for f, v in first.items()}
    df = pd.DataFrame(cols)
    df.index.name = "family"
    return df.sort_values(df.columns[0]).round(1)


def family_sentence(rec: ResultRecord, split: str = "image", k: int = 3) -> str:
    """The ``k`` families M = 1 gets least right and the ``k`` it gets most right, with their
    accuracies and the median size of their largest ground truth; and what the largest M's
    any-right reaches on the hardest: computed from ``rec``'s per-family results."""
    cells = _cells(rec).get(split, {})
    fam = cells.get("M1", {}).get("per_family")
    if not fam or len(fam) < 2 * k:
        return ""
    order = sorted(fam, key=lambda f: fam[f]["accuracy_top"])
    lo, hi = order[:k], order[-k:]

    def size(names: list[str]) -> str:
        o = sorted(fam[f]["opening_px"] for f in names)[len(names) // 2]
        p = sorted(fam[f]["plate_px"] for f in names)[len(names) // 2]
        return f"{o:.0f} x {p:.0f}"

    def accs(names: list[str], cell: dict, key: str = "accuracy_top") -> str:
        return ", ".join(f"{f} {cell[f][key]:.1f} %" for f in names)

    crop = rec.metrics["protocol"]["input_size"]
    text = (f"{SPLIT_NAMES[split].capitalize()}, M = 1 is least often right on {accs(lo, fam)} and most often on "
            f"{accs(hi, fam)}. The largest ground truth of the first {k} measures a median {size(lo)} crop "
            f"pixels (opening x plate, in the {crop}-px crop), that of the last {k} {size(hi)}.")
    multi = max(cells, key=lambda mm: int(mm[1:]))
    if multi != "M1" and "per_family" in cells[multi]:
        text += (f" With M = {multi[1:]}, the top-ranked hypothesis gets {accs(lo, cells[multi]['per_family'])} on the "
                 f"hardest, and one of the {multi[1:]} is right on {accs(lo, cells[multi]['per_family'], 'accuracy_upper')}.")
    return text


def table42(rec: ResultRecord) -> pd.DataFrame:
    """Table 4.2: the lower limit read both ways (all M right; the mean success over the M, what
    a random pick would score) and the upper limit (any right), with the thesis's values."""
    rows = []
    for k, cells in _cells(rec).items():
        for mm, v in cells.items():
            if mm == "M1":
                continue
            rows.append({"split": SPLIT_NAMES[k], "M": int(mm[1:]),
                         "lower: all M right": v["accuracy_lower"],
                         "lower: mean over the M": v["accuracy_mean_hypothesis"],
                         "lower (thesis)": thesis.T42["lower"][k].get(mm),
                         "upper: any right": v["accuracy_upper"], "upper (thesis)": thesis.T42["upper"][k].get(mm),
                         "top-ranked": v["accuracy_top"]})
    return pd.DataFrame(rows).set_index(["split", "M"]).round(1)


def speed_table(rec: ResultRecord) -> pd.DataFrame:
    """The two networks' times on this CPU in this run (one image, batch of one) and their ratio,
    the performance figure of the chapter; the thesis's FCRN took 56 ms on a Titan Xp."""
    rows = []
    for k in SPLIT_NAMES:
        if k not in rec.metrics or PEER not in rec.metrics[k]:
            continue
        peer = rec.metrics[k][PEER]
        for mm, v in _cells(rec)[k].items():
            rows.append({"split": SPLIT_NAMES[k], "FCRN": f"M = {mm[1:]}", "FCRN ms (network)": v["ms_per_image"]["network"],
                         "FCRN ms (with ranking and conversion)": v["ms_per_image"]["total"],
                         "GG-CNN ms (network)": peer["ms_per_image"]["network"],
                         "GG-CNN ms (with its smoothing and peak)": peer["ms_per_image"]["total"],
                         "ratio FCRN / GG-CNN (totals)": _ratio(v["ms_per_image"]["total"], peer["ms_per_image"]["total"]),
                         "FCRN top %": v["accuracy_top"], "GG-CNN top %": peer["accuracy_top"]})
    return pd.DataFrame(rows).set_index(["split", "FCRN"]).round(2) if rows else pd.DataFrame()


def _ratio(a: float | None, b: float | None) -> float | None:
    """``a / b``, or None when either time was not measured (a cell scored untimed)."""
    return None if a is None or b is None or not b else a / b


def fcrn_table(rec: ResultRecord) -> pd.DataFrame:
    """Tables 4.1 and 4.2 side by side with the thesis (its numbers are for Cornell): the
    top-ranked hypothesis, the lower (all right) and upper (any right) limits, the mean success
    of one hypothesis, this book's consistency ranking, the round-trip ceiling, and the time."""
    rows = []
    for kind, cells in _cells(rec).items():
        for mm, v in cells.items():
            th = rec.thesis.get(kind, {}).get(mm, {})
            rows.append({"split": SPLIT_NAMES[kind], "M": int(mm[1:]), "folds": v["folds"], "top (thesis)": th.get("accuracy_top"),
                         "top": v["accuracy_top"], "top s.d. over folds": v.get("accuracy_top_std"),
                         "lower (thesis)": th.get("accuracy_lower"), "lower: all right": v["accuracy_lower"],
                         "mean of one hypothesis": v["accuracy_mean_hypothesis"],
                         "mean of a decodable one": v["accuracy_mean_decodable"],
                         "upper (thesis)": th.get("accuracy_upper"), "upper: any right": v["accuracy_upper"],
                         "top, consistency ranking": v["accuracy_top_consistency"], "ceiling": v["accuracy_ceiling"],
                         "ms/image (one image)": v["ms_per_image"]["total"], "test images": v["test_images"]})
    return pd.DataFrame(rows).set_index(["split", "M"]).round(1)


def timing_table(rec: ResultRecord) -> pd.DataFrame:
    """Milliseconds per image: the network one image at a time (the headline), batched by 8
    (labelled), the ranking and the conversion of maps to rectangles."""
    return pd.DataFrame({f"{k} M={mm[1:]}": v["ms_per_image"] for k, c in _cells(rec).items()
                         for mm, v in c.items()}).T.round(1)


def peers_table() -> pd.DataFrame:
    """Table 4.1's other methods on Cornell, quoted from the thesis (not rerun)."""
    return pd.DataFrame([{"method (quoted, not rerun)": k, "image-wise (%)": v[0], "object-wise (%)": v[1]}
                         for k, v in thesis.PEERS_T41.items()]).set_index("method (quoted, not rerun)")


def fcrn_verdicts(rec: ResultRecord, random_gt: ResultRecord | None = None,
                  no_skips: ResultRecord | None = None) -> list[Verdict]:
    """The thesis's claims about Tables 4.1 and 4.2, decided by this run: several hypotheses
    ranked beat one; the ranking beats a random pick among its own hypotheses; any-right near
    the thesis's 96 to 99 % (at least 90 %); unseen shapes hardest; with a ``random_gt`` record
    (4.5.3, object-wise) a random ground truth is worse; with a ``no_skips`` record (4.5.4) the
    network without skip connections is at least as good (the thesis: skips cost about 3 %)."""
    out = []
    cells = _cells(rec)
    for kind, c in cells.items():
        name = SPLIT_NAMES[kind]
        if "M1" not in c or len(c) < 2:
            continue
        mk = max((k for k in c if k != "M1"), key=lambda k: int(k[1:]))
        v = c[mk]
        out.append(higher(f"{name}: the ranked choice of M = {mk[1:]} above one hypothesis (Table 4.1: "
                          f"{thesis.T41[kind].get(mk, 'n/a')} against {thesis.T41[kind]['M1']} %)",
                          f"M = {mk[1:]}", v["accuracy_top"], "M = 1", c["M1"]["accuracy_top"]))
        out.append(higher(f"{name}: the mixture-fit ranking picks better than chance among its {mk[1:]} hypotheses",
                          "the ranked choice", v["accuracy_top"], "a random pick among the maps that decode",
                          v["accuracy_mean_decodable"], ours=True))
        up = thesis.T42["upper"][kind].get(mk)
        out.append(higher(f"{name}: at least one of {mk[1:]} hypotheses right for nearly every image (Table 4.2's "
                          f"upper limit: {up} %; taken here as at least 90 %)", "any right", v["accuracy_upper"],
                          "90 %", 90.0, margin=-1e-9))
    m1 = {k: c["M1"]["accuracy_top"] for k, c in cells.items() if "M1" in c}
    if "shape" in m1 and len(m1) > 1:
        easiest = min((k for k in m1 if k != "shape"), key=lambda k: m1[k])
        t41 = thesis.T41
        out.append(higher(f"Unseen shapes are the hardest split (Table 4.1, M = 1: between-shape {t41['shape']['M1']}, "
                          f"object-wise {t41['object']['M1']}, image-wise {t41['image']['M1']} %)",
                          f"the lower of the other splits ({SPLIT_NAMES[easiest]})", m1[easiest], "between-shape",
                          m1["shape"]))
    if random_gt is not None:
        kind = next((k for k in ("object", "image") if k in random_gt.metrics and k in m1), None)
        if kind is not None:
            out.append(higher(f"A random ground truth each step is worse ({SPLIT_NAMES[kind]}; 4.5.3: "
                              f"{thesis.RANDOM_GT['random']:.0f} against {thesis.RANDOM_GT['largest']:.0f} %)",
                              "largest-area ground truth", m1[kind], "random ground truth",
                              random_gt.metrics[kind]["M1"]["accuracy_top"]))
    if no_skips is not None:
        kind = next((k for k in ("image", "object") if k in no_skips.metrics and k in m1), None)
        if kind is not None:
            with_skips = rec.metrics["protocol"]["skips"]
            a, b = (no_skips, rec) if with_skips else (rec, no_skips)
            out.append(higher(f"Long skip connections do not help ({SPLIT_NAMES[kind]}, M = 1, same budget; 4.5.4: "
                              "about 3 % worse with them)", "without skips", a.metrics[kind]["M1"]["accuracy_top"],
                              "with skips", b.metrics[kind]["M1"]["accuracy_top"], margin=-1e-9))
    return out


def cornell_verdicts(real: ResultRecord, sim: ResultRecord) -> list[Verdict]:
    """Does pretraining on synthetic scenes (sim-to-real) beat training on the Cornell images
    alone, per split, for M = 1?"""
    out = []
    for k in SPLIT_NAMES:
        a, b = _cells(sim).get(k, {}).get("M1"), _cells(real).get(k, {}).get("M1")
        if a and b:
            out.append(higher(f"{SPLIT_NAMES[k]}, M = 1: pretraining on synthetic scenes helps on Cornell",
                              "sim-to-real", a["accuracy_top"], "real images only", b["accuracy_top"], ours=True))
    return out


def cornell_table(real: ResultRecord, sim: ResultRecord | None = None) -> pd.DataFrame:
    """The Cornell subset: the FCRN trained on its images only, and pretrained on synthetic
    scenes then fine-tuned (sim-to-real), per split and M, with GG-CNN (real only)."""
    rows = []
    for name, rec in (("real images only", real), ("synthetic, then real (sim-to-real)", sim)):
        if rec is None:
            continue
        for k, c in _cells(rec).items():
            for mm, v in c.items():
                rows.append({"training": name, "split": SPLIT_NAMES[k], "method": f"FCRN M = {mm[1:]}",
                             "top": _top(v), "any right": round(v["accuracy_upper"], 1),
                             "folds": v["folds"], "thesis": thesis.T41[k].get(mm)})
            if PEER in rec.metrics[k]:
                rows.append({"training": name, "split": SPLIT_NAMES[k], "method": "GG-CNN",
                             "top": _top(rec.metrics[k][PEER]), "any right": None,
                             "folds": rec.metrics[k][PEER]["folds"], "thesis": None})
    return pd.DataFrame(rows).set_index(["training", "split", "method"])


def _multi(row: dict) -> dict:
    """A recipe row's scores at the largest M (records from before it was trained: none)."""
    return row.get("multi") or {}


def recipe_table(rec: ResultRecord) -> pd.DataFrame:
    """``fcrn-recipe``: each row's accuracy on the same test crops (image-wise) at M = 1 and at
    the profile's largest M, and the difference to the row it is compared with: the profile's
    recipe against the same recipe on fewer scenes (what the scenes buy), each changed recipe
    against the profile's (what the change costs); and the seconds each took to train and score
    its networks (two where the row has the largest M, else one)."""
    v = rec.metrics["variants"]
    names = list(v)
    profile = names[1]
    multi = _multi(v[profile]).get("hypotheses")
    rows = {}
    for i, name in enumerate(names):
        ref = names[0] if i == 1 else (profile if i > 1 else None)
        x, mx = v[name], _multi(v[name])
        row = {"M = 1 top %": round(x["accuracy_top"], 1),
               "M = 1 bought (points)": None if ref is None else round(x["accuracy_top"] - v[ref]["accuracy_top"], 1)}
        if multi:
            has, against = bool(mx), ref is not None and bool(_multi(v[ref]))
            row[f"M = {multi} top %"] = round(mx["accuracy_top"], 1) if has else None
            row[f"M = {multi} bought (points)"] = (round(mx["accuracy_top"] - _multi(v[ref])["accuracy_top"], 1)
                                                   if has and against else None)
            row[f"M = {multi} any right %"] = round(mx["accuracy_upper"], 1) if has else None
        row.update({"M = 1 top % on 150 of its training crops": round(x["accuracy_top_train"], 1),
                    "against": ref or "", "training images": x["train_images"],
                    "epochs trained": x.get("epochs_trained"),  # (records from before: none)
                    "networks": 2 if mx else 1, "seconds (train and score)": round(x["seconds"], 1),
                    "threads": x["threads"]})
        rows[name] = row
    return pd.DataFrame(rows).T


def _row_changing(v: dict, profile: str, key: str) -> str | None:
    """The recipe row whose settings differ from the profile row's in ``key`` alone, if any."""
    base = v[profile].get("settings", {})
    for name, row in v.items():
        s = row.get("settings", {})
        if {k for k in base if s.get(k) != base[k]} == {key}:
            return name
    return None


def recipe_verdicts(rec: ResultRecord) -> list[Verdict]:
    """What the recipe's choices buy in this run: more scenes and the schedule each raise the
    accuracy; the skips help; where the record has the largest M: it beats M = 1 with the
    profile's recipe, not with the foreground weight, and gains from the profile's epochs; reading
    faint maps helps M = 1 and the largest M; the thesis's augmented copies help both; caching the features makes a training step faster."""
    v = rec.metrics["variants"]
    n = list(v)
    top = {k: v[k]["accuracy_top"] for k in n}
    ms = rec.metrics["step_ms"]
    cached, frozen, trained = ms["encoder frozen, features cached"], ms["encoder frozen"], ms["encoder trained"]
    out = [higher("The profile's network fits its training crops far better than the test crops (short of data, "
                  "not of capacity)", "its training crops", v[n[1]]["accuracy_top_train"], "the test crops", top[n[1]],
                  margin=20.0, ours=True),
           higher("More scenes help", "all the profile's scenes", top[n[1]], "fewer scenes", top[n[0]], ours=True),
           higher("The one-cycle schedule helps", "one-cycle", top[n[1]], "constant", top[n[2]], ours=True),
           higher("Long skip connections help a frozen encoder at this size", "with skips", top[n[1]],
                  "without", top[n[3]], ours=True)]
    strict = _row_changing(v, n[1], "only_clear_maps")  # (records from before that row: none)
    if strict:
        out.append(higher("Reading the maps whose second plate is faint helps M = 1 (this book's reading, not the "
                          "thesis's)", "faint maps read", top[n[1]], "only clear maps", top[strict], ours=True))
    aug = _row_changing(v, n[1], "copies")  # (records from before that row: none)
    copies = aug and f"{aug.split(': ')[1]} (4.4.2's augmentation)"
    if aug:
        out.append(higher(f"At the profile's epochs, {copies} help M = 1", "with the copies", top[aug], "without",
                          top[n[1]], ours=True))
    m = _multi(v[n[1]]).get("hypotheses")
    if m:
        many = _multi(v[n[1]])["accuracy_top"]
        out.append(higher(f"With the profile's recipe, M = {m} hypotheses beat one (Table 4.1)", f"M = {m}", many,
                          "M = 1", top[n[1]]))
        fg, ep = _row_changing(v, n[1], "fg_weight"), _row_changing(v, n[1], "epochs")
        if fg and _multi(v[fg]):
            out.append(higher(f"With {fg.split(' instead')[0]} (this book's earlier loss), M = {m} hypotheses do not "
                              "beat one", f"M = {m}", _multi(v[fg])["accuracy_top"], "M = 1", top[fg], expect=False,
                              ours=True))
        if strict and _multi(v[strict]):
            out.append(higher(f"Reading faint maps, with the clear ones ranked first, helps M = {m}", "faint maps read",
                              many, "only clear maps", _multi(v[strict])["accuracy_top"], ours=True))
        if aug and _multi(v[aug]):
            out.append(higher(f"At the profile's epochs, {copies} help M = {m}", "with the copies",
                              _multi(v[aug])["accuracy_top"], "without", many, ours=True))
        if ep and _multi(v[ep]):  # (none in smoke, whose one epoch cannot be halved)
            fewer = ep.split(" instead")[0]
            out.append(higher(f"The profile's epochs ({v[n[1]]['settings']['epochs']}) help M = {m} against {fewer}",
                              "the profile's epochs", many, fewer, _multi(v[ep])["accuracy_top"], ours=True))
    out.append(Verdict("Caching the frozen encoder's features makes a step faster", cached < frozen < trained,
                       f"one step on {rec.metrics['batch']} crops takes {trained:.0f} ms with the encoder trained, "
                       f"{frozen:.0f} ms frozen and {cached:.0f} ms with its features cached "
                       f"({trained / cached:.1f} times faster than training it).", dict(ms)))
    return out


def scale_sentence(rec: ResultRecord) -> str:
    """How much data this run had, and how much one test image moves a number."""
    p = rec.metrics["protocol"]
    first = next(iter(_cells(rec).values()))
    cell = next(iter(first.values()))
    per_fold = cell["test_images"] / max(1, cell["folds"])
    return (f"This run: {p['images']} images of {rec.dataset}, {cell['folds']} fold(s) evaluated with about "
            f"{per_fold:.0f} test images each, so one test image moves an accuracy by {100 / max(1, per_fold):.1f} "
            f"points; {p['epochs']} epochs at {p['input_size']} px.")
