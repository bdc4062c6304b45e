"""The thesis's statistics for the grip classifiers (3.4.5): the two-way repeated-measures
ANOVA over fold means (statsmodels) and the post-hoc paired t-test (scipy)."""

from __future__ import annotations

from typing import Any

import pandas as pd

from .protocol import CVResult


def rm_anova(woc: dict[str, CVResult], boc: dict[str, CVResult]) -> dict[str, Any]:
    """Two-way repeated-measures ANOVA (cross-validation type x number of layers) over fold
    means, each fold index a subject, as 3.4.5; with statsmodels' AnovaRM."""
    from statsmodels.stats.anova import AnovaRM

    rows = []
    for cv, results in (("WOC", woc), ("BOC", boc)):
        for layers, res in results.items():
            for fold, acc in res.fold_means().items():
                rows.append({"fold": fold, "cv": cv, "layers": layers, "accuracy": acc})
    df = pd.DataFrame(rows)
    if df["fold"].nunique() < 2:
        return {"note": "needs at least two folds"}
    table = AnovaRM(df, "accuracy", "fold", within=["cv", "layers"]).fit().anova_table
    name = {"cv": "cv", "layers": "layers", "cv:layers": "interaction"}
    return {name[k]: {"F": float(r["F Value"]), "df_num": float(r["Num DF"]), "df_den": float(r["Den DF"]),
                      "p": float(r["Pr > F"])} for k, r in table.iterrows()}


def paired_t(a: CVResult, b: CVResult) -> dict[str, float]:
    """Paired t-test of two architectures' fold means (the thesis's post-hoc test)."""
    from scipy.stats import ttest_rel

    ma, mb = a.fold_means(), b.fold_means()
    if len(ma) < 2:
        return {"t": float("nan"), "df": float(len(ma) - 1), "p": float("nan")}
    t = ttest_rel(mb.values, ma.values)
    return {"t": float(t.statistic), "df": float(len(ma) - 1), "p": float(t.pvalue)}
