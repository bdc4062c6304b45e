"""The grip-classification experiments: ``cnn-cv`` (thesis 3.3 to 3.5), ``sift-vs-cnn`` (2.3)
and ``transfer`` (3.6).  The last two score their methods on the folds of ``cnn-cv`` and take
the CNN's accuracies from its record, through the registry (computed, or reused when every
setting matches; the record says which)."""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from tqdm.auto import tqdm

from ..data.base import GraspDataset
from ..data.labels import with_grips
from ..models.cnn import TABLE33_CODES
from ..models.pretrained import LiteClassifier
from ..models.resnet import ResNet18
from ..registry import Context, Outcome, Param, experiment
from ..timing import median_ms, single_thread
from ..training import TrainSettings
from . import thesis
from .deep import deep_cv, lite_features, ms_per_image
from .features import BagOfVisualWords, hog_features, linear_svm
from .preprocess import preprocess_for
from .protocol import CVPlan, CVResult, cv_splits, evaluate_folds, latency_ms, load_grip_data, network, run_cv
from .stats import paired_t, rm_anova

TURNTABLES = ("synthetic-turntable", "coil100", "aloi")
CV_KINDS = ("woc", "boc", "object_recognition")


@experiment("cnn-cv", "the 1- and 2-layer CNN grip classifiers: object recognition, WOC and BOC, Table 3.3, ANOVA",
            datasets=TURNTABLES,
            params=(Param("table33", bool, True, "also run the other Table 3.3 variants (fewer folds and epochs)"),
                    Param("codes", "strs", None, "the Table 3.3 variants to run besides 11RMN and 21RMN",
                          choices=TABLE33_CODES),
                    Param("grips", int, 4, "4 (the thesis's grips) or 5 (with lateral, beyond the thesis; synthetic "
                          "data only, whose objects' dimensions decide it)", choices=(4, 5))))
def cnn_cv(ctx: Context, table33: bool = True, codes: tuple[str, ...] | None = None, grips: int = 4) -> Outcome:
    """Metrics per architecture code: ``woc``, ``boc``, ``object_recognition`` (each with
    ``accuracy_mean``, ``per_class`` ...), ``mean_woc_boc`` and ``latency_ms``; plus ``anova``
    and ``paired_t_boc`` over the two main networks (11RMN and 21RMN)."""
    config, dataset, progress = ctx.config, ctx.dataset, ctx.progress
    ds = load_grip_data(config, dataset, ctx.data, progress)
    if grips != 4:
        ds = with_grips(ds, grips)
    cnn = config.cnn
    prep = preprocess_for(dataset)
    X = prep(ds.images)
    settings = TrainSettings.from_config(cnn)
    small = TrainSettings(cnn.table33_epochs, settings.batch_size, settings.lr, settings.momentum,
                          settings.weight_decay, settings.optimizer, settings.schedule)
    seed = config.seed
    woc_split, boc_split = cv_splits(ds, config)
    woc_small, boc_small = woc_split.head(cnn.table33_folds), boc_split.head(cnn.table33_folds)
    main = list(thesis.MAIN_ARCHS.values())
    extra = [c for c in (codes or (TABLE33_CODES if table33 else ())) if c not in main]
    metrics: dict[str, Any] = {}
    results: dict[str, dict[str, CVResult]] = {cv: {} for cv in CV_KINDS}

    def three(code: str, budget: str, st: TrainSettings, inits: int, wf, bf, keep: bool) -> list[CVPlan]:
        return [CVPlan(f"{code}/{budget}/woc", code, wf, inits, st),
                CVPlan(f"{code}/{budget}/boc", code, bf, inits, st, keep=keep),
                CVPlan(f"{code}/{budget}/object_recognition", code, woc_small, 1, st, target="object")]

    def summaries(code: str, budget: str) -> dict[str, Any]:
        out = {cv: done[f"{code}/{budget}/{cv}"].summary() for cv in CV_KINDS}
        out["object_recognition"].pop("per_class", None)
        return out

    # every (architecture, split, fold, initialisation) cell of the experiment in one grid
    plans: list[CVPlan] = []
    for code in main + extra:
        is_main = code in main
        if is_main:
            plans += three(code, "main", settings, cnn.inits, woc_split, boc_split, keep=True)
        if not is_main or extra:  # Table 3.3: every variant under one protocol, the main networks again
            plans += three(code, "table33", small, 1, woc_small, boc_small, keep=False)
    done = run_cv(plans, X, ds, seed, dataset, cnn, run_cells=ctx.run_cells)
    for code in main + extra:
        is_main = code in main
        budget, st, inits = ("main", settings, cnn.inits) if is_main else ("table33", small, 1)
        for cv in CV_KINDS:
            results[cv][code] = done[f"{code}/{budget}/{cv}"]
        model = results["boc"][code].model or network(code, dataset, cnn, X.shape[2:], len(ds.classes))
        m = {**summaries(code, budget),
             "latency_ms": latency_ms(model, prep, ds.images[0], repeats=50 if is_main else 10),
             "protocol": {"folds": len(results["woc"][code].fold_means()), "inits": inits, "epochs": st.epochs,
                          "filters": model.features[0].out_channels}}
        m["mean_woc_boc"] = (m["woc"]["accuracy_mean"] + m["boc"]["accuracy_mean"]) / 2
        if extra:
            m["table33"] = summaries(code, "table33") if is_main else {cv: m[cv] for cv in CV_KINDS}
            m["table33"]["protocol"] = {"folds": len(woc_small), "inits": 1, "epochs": small.epochs}
        metrics[code] = m
    layer_of = {v: k for k, v in thesis.MAIN_ARCHS.items()}
    metrics["anova"] = rm_anova({layer_of[c]: results["woc"][c] for c in main},
                                {layer_of[c]: results["boc"][c] for c in main})
    metrics["paired_t_boc"] = paired_t(results["boc"]["11RMN"], results["boc"]["21RMN"])
    metrics["pooled"] = {cv: {"accuracy_mean": float(np.mean([metrics[c][cv]["accuracy_mean"] for c in main]))}
                         for cv in ("woc", "boc")}
    metrics["chance"] = {"woc": metrics["21RMN"]["woc"].get("chance", {}),
                         "boc": metrics["21RMN"]["boc"].get("chance", {})}
    metrics["data"] = {"images": len(ds), "objects": int(len(ds.objects)), "objects_per_class": ds.class_counts("object"),
                       "input_size": list(prep.size),
                       "view_step": 1 if dataset.startswith("synthetic") else cnn.real_view_step}
    return Outcome(metrics=metrics, thesis=thesis.cnn_numbers(dataset), data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "X": X, "results": results, "preprocess": prep,
                              "splits": {"woc": woc_split, "boc": boc_split}})


def cnn_rows(ctx: Context, ds: GraspDataset, names: dict[str, str]) -> dict[str, dict[str, Any]]:
    """The CNNs' accuracies on the ``cnn-cv`` folds of ``ds``, from its record (``names``: row
    name to architecture code); their one-image latency is measured here, on a network of the
    same architecture (its weights do not change the time)."""
    rec = ctx.require("cnn-cv", fingerprint=ds.fingerprint())
    prep = preprocess_for(ctx.dataset)
    rows = {}
    for name, code in names.items():
        model = network(code, ctx.dataset, ctx.config.cnn, prep.size, len(ds.classes))
        rows[name] = {**{cv: dict(rec.metrics[code][cv]) for cv in CV_KINDS},
                      "latency": latency_ms(model, prep, ds.images[0], 30)}
    return rows


@experiment("sift-vs-cnn", "dense-SIFT bag of words and HOG with linear SVMs against the 1- and 2-layer CNNs",
            datasets=TURNTABLES)
def sift_vs_cnn(ctx: Context) -> Outcome:
    """Metrics per method: ``woc`` / ``boc`` / ``object_recognition`` summaries, ``per_class``
    (between-object) and ``ms_per_image`` (features, classify, total; one image at a time)."""
    config, progress = ctx.config, ctx.progress
    cc = config.classical
    ds = load_grip_data(config, ctx.dataset, ctx.data, progress)
    woc, boc = cv_splits(ds, config)
    orf = woc.head(config.cnn.table33_folds)
    bovw = BagOfVisualWords(cc.n_words, cc.sift_step, cc.sift_size, cc.max_descriptors, config.seed)
    descs = bovw.descriptors(tqdm(ds.images, desc="dense SIFT", disable=not progress, leave=False))
    hogs = np.stack([hog_features(im) for im in tqdm(ds.images, desc="HOG", disable=not progress, leave=False)])
    with single_thread():  # one image at a time, one thread, as every method's ms per image
        feature_ms = {"SIFT-BoVW": median_ms(lambda: bovw.descriptors(ds.images[:1])),
                      "HOG": median_ms(lambda: hog_features(ds.images[0]))}
    last: dict[str, Any] = {}

    def sift_fp(tr, ytr, te, _f, _r):
        book = BagOfVisualWords(cc.n_words, cc.sift_step, cc.sift_size, cc.max_descriptors, config.seed)
        book.fit([descs[i] for i in tr])  # the codebook sees training images only
        svm = linear_svm(cc.svm_c, config.seed).fit(book.transform([descs[i] for i in tr]), ytr)
        last["SIFT-BoVW"] = lambda i: svm.predict(book.transform([descs[i]]))
        return svm.predict(book.transform([descs[i] for i in te]))

    def hog_fp(tr, ytr, te, _f, _r):
        svm = linear_svm(cc.svm_c, config.seed).fit(hogs[tr], ytr)
        last["HOG"] = lambda i: svm.predict(hogs[i][None])
        return svm.predict(hogs[te])

    results: dict[str, dict[str, CVResult]] = {}
    timing: dict[str, dict[str, float]] = {}
    for name, fp in (("SIFT-BoVW", sift_fp), ("HOG", hog_fp)):
        results[name] = {"woc": evaluate_folds(ds, fp, woc, name, progress=progress),
                         "object_recognition": evaluate_folds(ds, fp, orf, name, "object", progress=progress),
                         "boc": evaluate_folds(ds, fp, boc, name, progress=progress)}  # leaves the BOC model in `last`
        with single_thread():
            cls_ms = median_ms(lambda: last[name](0))
        timing[name] = {"features": feature_ms[name], "classify": cls_ms, "total": feature_ms[name] + cls_ms}
    metrics: dict[str, Any] = {}
    for name in ("SIFT-BoVW", "HOG"):
        s = {cv: results[name][cv].summary() for cv in CV_KINDS}
        s["object_recognition"].pop("per_class", None)
        metrics[name] = {**s, "per_class": s["boc"]["per_class"], "ms_per_image": timing[name]}
    for name, row in cnn_rows(ctx, ds, {"CNN 1-layer": "11RMN", "CNN 2-layer": "21RMN"}).items():
        lat = row.pop("latency")
        metrics[name] = {**row, "per_class": row["boc"]["per_class"],
                         "ms_per_image": {"features": lat["preprocess"] + lat["features"], "classify": lat["classify"],
                                          "total": lat["total"]}}
    metrics["protocol"] = {"woc_folds": len(woc), "boc_folds": len(boc), "n_words": cc.n_words, "images": len(ds),
                           "cnn_epochs": config.cnn.epochs, "cnn_inits": config.cnn.inits}
    th = thesis.cnn_numbers(ctx.dataset)
    th_t = {"CNN 1-layer": {k: v for k, v in th.get("11RMN", {}).items() if k in ("woc", "boc")},
            "CNN 2-layer": {k: v for k, v in th.get("21RMN", {}).items() if k in ("woc", "boc")}}
    return Outcome(metrics=metrics, thesis=th_t, data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "results": results})


TRANSFER_METHODS = thesis.TRANSFER_METHODS


@experiment("transfer", "ImageNet EfficientNet-Lite0 (probe, fine-tuned) and ResNet-18 from scratch against the 2-layer CNN",
            datasets=TURNTABLES)
def transfer(ctx: Context) -> Outcome:
    """Metrics per method: ``woc`` and ``boc`` summaries, ``per_class`` (between-object) and
    ``ms_per_image`` (one image: resize, normalise, classify)."""
    config, progress = ctx.config, ctx.progress
    tc = config.transfer
    ds = load_grip_data(config, ctx.dataset, ctx.data, progress)
    woc, boc = cv_splits(ds, config)
    nf = max(1, min(tc.finetune_folds, len(boc)))
    woc_ft, boc_ft = woc.head(nf), boc.head(nf)
    results: dict[str, dict[str, CVResult]] = {}
    timing: dict[str, float] = {}
    # 1. linear probe on frozen ImageNet features
    feats = lite_features(ds.images, tc.image_size, progress=progress)

    def probe_fp(tr, ytr, te, _f, _r):
        clf = make_pipeline(StandardScaler(), LogisticRegression(C=tc.probe_c, max_iter=2000))
        return clf.fit(feats[tr], ytr).predict(feats[te])

    name = TRANSFER_METHODS[0]
    results[name] = {"woc": evaluate_folds(ds, probe_fp, woc, name, progress=progress),
                     "boc": evaluate_folds(ds, probe_fp, boc, name, progress=progress)}
    timing[name] = ms_per_image(LiteClassifier(len(ds.classes), pretrained=True), ds.images[0], tc.image_size)
    # 2. fine-tuned, 3. from scratch: fewer folds, thinned training views (profile)
    ft = TrainSettings(tc.finetune_epochs, tc.batch_size, tc.lr, tc.momentum, tc.weight_decay)
    sc = TrainSettings(tc.finetune_epochs, tc.batch_size, tc.scratch_lr, tc.momentum, tc.scratch_weight_decay)
    scratch_size = max(32, int(round(tc.image_size * tc.scratch_scale)))
    for name, make, size, st in ((TRANSFER_METHODS[1], lambda: LiteClassifier(len(ds.classes), pretrained=True),
                                  tc.image_size, ft),
                                 (TRANSFER_METHODS[2], lambda: ResNet18(len(ds.classes)), scratch_size, sc)):
        b, model = deep_cv(ds, boc_ft, make, size, st, tc.view_step, config.seed + 1, name, progress)
        results[name] = {"boc": b}
        if tc.finetune_woc:
            results[name]["woc"] = deep_cv(ds, woc_ft, make, size, st, tc.view_step, config.seed, name, progress)[0]
        timing[name] = ms_per_image(model, ds.images[0], size)
    metrics: dict[str, Any] = {}
    for name in TRANSFER_METHODS[:3]:
        s = {cv: results[name][cv].summary() if cv in results[name] else
             {"accuracy_mean": None, "note": "not run in this profile (transfer.finetune_woc is off)"}
             for cv in ("woc", "boc")}
        metrics[name] = {**s, "per_class": s["boc"]["per_class"], "ms_per_image": timing[name]}
    # 4. the two-layer CNN on the same folds, from the cnn-cv record; its mean over the folds
    # the deep networks were trained on (the first nf) is what they are compared with
    row = cnn_rows(ctx, ds, {TRANSFER_METHODS[3]: "21RMN"})[TRANSFER_METHODS[3]]
    metrics[TRANSFER_METHODS[3]] = {"woc": row["woc"], "boc": row["boc"], "per_class": row["boc"]["per_class"],
                                    "ms_per_image": row["latency"]["total"],
                                    "boc_on_finetune_folds": float(np.mean(row["boc"]["fold_means"][:nf])),
                                    "woc_on_finetune_folds": float(np.mean(row["woc"]["fold_means"][:nf]))}
    metrics["protocol"] = {"image_size": tc.image_size, "scratch_size": scratch_size, "probe_folds": len(boc),
                           "finetune_folds": nf, "finetune_epochs": tc.finetune_epochs, "view_step": tc.view_step,
                           "finetune_woc": tc.finetune_woc, "lr": tc.lr, "batch_size": tc.batch_size,
                           "images": len(ds), "backbone": "EfficientNet-Lite0, ImageNet weights"}
    th = thesis.cnn_numbers(ctx.dataset)
    th_t: dict[str, Any] = {"CNN 2-layer": {k: v for k, v in th.get("21RMN", {}).items() if k == "boc"}}
    if ctx.dataset != "coil100":
        th_t["EfficientNet-Lite0 fine-tuned"] = {"boc": dict(thesis.T39), "per_class": dict(thesis.T39["per_class"])}
    return Outcome(metrics=metrics, thesis=th_t, data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "results": results})
