"""The claims registry, the results page's table and ``visgrasp report``: each claim reads the
numbers its chapter shows, flips when they cross its rule, and is "not run" (never a stale
number) without a usable record."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import nbformat
import pytest

from visgrasp_lite import claims, registry
from visgrasp_lite.cli import main
from visgrasp_lite.config import get_config
from visgrasp_lite.grasp import report as grasp_report
from visgrasp_lite.grip import report as grip_report
from visgrasp_lite.hashing import source_fingerprint
from visgrasp_lite.realtime import report as rt_report
from visgrasp_lite.results import ResultRecord

ROOT = Path(__file__).resolve().parents[1]

# the claims issue 17 asks for, by the ids the parts give them
REQUIRED = ("woc-above-boc", "layers-anova", "best-coil-architecture", "pretrained-not-better", "sift-weaker",
            "sift-slower", "realtime-84", "correction-raises-success", "m5-above-m1-shape",
            "largest-gain-between-shapes", "upper-limit-98", "random-ground-truth-worse", "skips-cost",
            "multitask-cost", "multitask-time", "maps-add-a5", "depth-not-helping-a3", "cnn-time", "realtime-time",
            "fcrn-time")


def _record(directory: Path, experiment: str, dataset: str, metrics: dict, params: dict | None = None,
            profile: str = "smoke", seed: int = 0, code: str | None = None, config: dict | None = None) -> Path:
    """A record as ``registry.run`` writes it (this code version, the profile's config)."""
    exp = registry.get(experiment)
    variant = exp.variant(exp.resolve_params(params or {}))
    rec = ResultRecord(experiment=experiment, profile=profile, dataset=dataset, metrics=metrics,
                       config=config or {**get_config(profile, seed).to_dict(), "params": {}}, seed=seed,
                       params=variant, code=source_fingerprint() if code is None else code, created="2026-12-14")
    return rec.save(directory)


def _finding(directory: Path, claim_id: str, dataset: str, seed: int = 0, seeds=None) -> claims.Finding:
    (claim,) = [c for c in claims.collect() if c.id == claim_id]
    run = claims.open_run(directory, "smoke", seed)
    (f,) = [f for f in claims.evaluate(run, [claim], seeds=seeds, datasets="all") if f.dataset == dataset]
    return f


def _nested(flat: dict) -> dict:
    out: dict = {}
    for key, value in flat.items():
        d = out
        *head, last = key.split(".")
        for k in head:
            d = d.setdefault(k, {})
        d[last] = value
    return out


# ----------------------------------------------------------------------------- the registry itself


def test_registry_lists_the_claims_with_sections_rules_and_chapter_sections():
    cs = claims.collect()
    ids = [c.id for c in cs]
    assert len(ids) == len(set(ids))
    assert set(REQUIRED) <= set(ids)
    headings = {}
    for nb_path in (ROOT / "chapters").glob("*.ipynb"):
        nb = nbformat.read(nb_path, as_version=4)
        headings[nb_path.stem] = [line.lstrip("#").strip() for c in nb.cells if c.cell_type == "markdown"
                                  for line in c.source.splitlines() if line.startswith("#")]
    exps = registry.available()
    for c in cs:
        assert re.match(r"^\d+(\.\d+)*$", c.section), c.id
        assert c.source.experiment in exps, c.id
        assert set(claims.datasets_of(c)) <= set(exps[c.source.experiment].datasets), c.id
        stem, heading = c.chapter
        assert heading in headings[stem], f"{c.id}: no section {heading!r} in {stem}"
        assert c.rule.describe()


def test_anchor_is_the_id_sphinx_gives_a_heading():
    docutils = pytest.importorskip("docutils.nodes")
    for nb_path in (ROOT / "chapters").glob("*.ipynb"):
        nb = nbformat.read(nb_path, as_version=4)
        for c in nb.cells:
            for line in c.source.splitlines() if c.cell_type == "markdown" else ():
                if line.startswith("#"):
                    title = line.lstrip("#").strip()
                    assert claims.anchor(title) == docutils.make_id(title), title


def test_bad_declarations_are_refused():
    with pytest.raises(ValueError, match="either b"):
        claims.Rule("above", "a")
    with pytest.raises(ValueError, match="not among its quantities"):
        claims.Claim("x", "1.1", "x", claims.Source("cnn-cv"), (claims.Quantity("a", ("k",)),),
                     claims.Rule("above", "a", "b"), ("02_cnn", ""))
    with pytest.raises(ValueError, match="how="):
        claims.Quantity("a", ("k",), how="median")


# ----------------------------------------------------------------------------- the same numbers as the chapters


def test_findings_carry_the_numbers_the_chapters_show(smoke):
    run = claims.open_run(smoke["out"], "smoke", 1)
    found = {(f.claim.id, f.dataset): f for f in claims.evaluate(run)}

    rec, _ = smoke["cnn-cv"]
    (v,) = [v for v in grip_report.cnn_verdicts(rec) if v.claim.startswith("Within-object above")]
    f = found[("woc-above-boc", "synthetic-turntable")]
    assert f.values["WOC"] == pytest.approx(v.numbers["WOC"]) and f.values["BOC"] == pytest.approx(v.numbers["BOC"])
    assert f.status in ("agrees", "disagrees") and f.records == [rec.filename]
    p = rec.metrics["anova"].get("layers", {}).get("p")
    assert found[("layers-anova", "synthetic-turntable")].values["p (layers)"] == (p if p == p else None)

    rec, _ = smoke["sift-vs-cnn"]
    slow = [v for v in grip_report.sift_verdicts(rec) if v.claim.startswith("SIFT with its bag of words slower")][0]
    f = found[("sift-slower", "synthetic-turntable")]
    assert f.values["SIFT ms/image"] == pytest.approx(slow.numbers["sift_ms"])
    assert f.values["CNN ms/image"] == pytest.approx(slow.numbers["cnn_ms"])
    assert f.status == ("agrees" if slow.holds else "disagrees")
    # HOG's place between SIFT and the CNN is two claims; the chapter's verdict holds when both agree
    (hog,) = [v for v in grip_report.sift_verdicts(rec) if v.claim.startswith("HOG faster than SIFT")]
    both = [found[(c, "synthetic-turntable")].status for c in ("hog-faster-than-sift", "hog-slower")]
    assert found[("hog-slower", "synthetic-turntable")].values["HOG ms/image"] == pytest.approx(hog.numbers["hog_ms"])
    assert hog.holds == (both == ["agrees", "agrees"])

    rec, _ = smoke["realtime"]
    (rt,) = [v for v in rt_report.realtime_verdicts(rec) if v.claim.startswith("The thesis's accuracy")]
    f = found[("realtime-84", "synthetic-webcam")]
    assert f.values["accuracy"] == pytest.approx(rec.metrics["accuracy"])
    assert f.thesis["accuracy"] == 84.0 and f.status == ("agrees" if rt.holds else "disagrees")

    rec, _ = smoke["fcrn"]
    f = found[("m5-above-m1-image", "synthetic-scenes")]
    assert f.values["M = 1"] == pytest.approx(rec.metrics["image"]["M1"]["accuracy_top"])
    assert f.status == "undecided" and "M = 5" in f.text  # smoke trains M = 1 and 3 only
    (v,) = [v for v in grasp_report.fcrn_verdicts(rec) if v.claim.startswith("image-wise: the ranked choice")]
    assert v.numbers["M = 1"] == pytest.approx(f.values["M = 1"])  # the chapter's largest M is 3 here

    # experiments the smoke fixture did not run: not run, with the missing file named
    f = found[("multitask-cost", "synthetic-scenes")]
    assert f.status == claims.NOT_RUN and "multitask__synthetic-scenes__smoke__seed=1.json" in f.text
    assert found[("random-ground-truth-worse", "synthetic-scenes")].status == claims.NOT_RUN
    html = claims.to_html(list(found.values()))
    assert html.count("<tr>") == len(found) + 1 and 'href="02_cnn.html#' in html


# ----------------------------------------------------------------------------- verdicts flip across their rules


def test_above_with_margin_flips_and_reports_its_spread(tmp_path):
    def cnn(woc, boc, sd=1.0):
        m = {f"{c}.{cv}.accuracy_mean": v for c in ("11RMN", "21RMN") for cv, v in (("woc", woc), ("boc", boc))}
        m |= {f"{c}.{cv}.std_across_selection": sd for c in ("11RMN", "21RMN") for cv in ("woc", "boc")}
        return _nested(m)

    _record(tmp_path, "cnn-cv", "synthetic-turntable", cnn(90.0, 80.0))
    f = _finding(tmp_path, "woc-above-boc", "synthetic-turntable")
    assert f.status == "agrees" and f.values == {"WOC": 90.0, "BOC": 80.0} and f.thesis["WOC"] == 85.29
    assert f.within_spread is False and "beyond the spread" in f.verdict_text()
    _record(tmp_path, "cnn-cv", "synthetic-turntable", cnn(84.0, 80.0))  # above, but not by more than 5
    f = _finding(tmp_path, "woc-above-boc", "synthetic-turntable")
    assert f.status == "disagrees" and f.within_spread is True and "within the spread" in f.verdict_text()
    _record(tmp_path, "cnn-cv", "synthetic-turntable", cnn(84.0, 80.0, sd=0.5))
    assert _finding(tmp_path, "woc-above-boc", "synthetic-turntable").within_spread is False


def test_significance_threshold_and_among_best_flip(tmp_path):
    _record(tmp_path, "cnn-cv", "coil100", {"anova": {"layers": {"p": 0.3}}})
    assert _finding(tmp_path, "layers-anova", "coil100").status == "agrees"
    _record(tmp_path, "cnn-cv", "coil100", {"anova": {"layers": {"p": 0.01}}})
    assert _finding(tmp_path, "layers-anova", "coil100").status == "disagrees"
    _record(tmp_path, "cnn-cv", "coil100", {"anova": {"layers": {"p": float("nan")}}})
    assert _finding(tmp_path, "layers-anova", "coil100").status == "undecided"

    codes = ("11TAN", "11RMN", "22TAN", "22RMN", "21RMN", "22RML")
    boc = {c: 60.0 for c in codes}
    _record(tmp_path, "cnn-cv", "coil100", _nested({f"{c}.table33.boc.accuracy_mean": v for c, v in
                                                    (boc | {"22RMN": 61.5}).items()}))
    f = _finding(tmp_path, "best-coil-architecture", "coil100")
    assert f.status == "agrees" and f.thesis["21RMN"] == 55.75
    _record(tmp_path, "cnn-cv", "coil100", _nested({f"{c}.table33.boc.accuracy_mean": v for c, v in
                                                    (boc | {"22RMN": 62.5}).items()}))
    assert _finding(tmp_path, "best-coil-architecture", "coil100").status == "disagrees"


def test_thresholds_ranges_and_second_records_flip(tmp_path):
    rt = lambda acc: {"accuracy": acc, "seeds": {"runs": [{"accuracy": acc - 1}, {"accuracy": acc + 1}]}}  # noqa: E731
    _record(tmp_path, "realtime", "synthetic-webcam", rt(85.0))
    f = _finding(tmp_path, "realtime-84", "synthetic-webcam")
    assert f.status == "agrees" and f.spread == pytest.approx(2 ** 0.5) and f.within_spread is True
    _record(tmp_path, "realtime", "synthetic-webcam", rt(80.0))
    assert _finding(tmp_path, "realtime-84", "synthetic-webcam").status == "disagrees"

    mt = lambda s, m: _nested({"boc.single.accuracy_top": s, "boc.multi.accuracy_top": m})  # noqa: E731
    _record(tmp_path, "multitask", "synthetic-scenes", mt(80.0, 77.0))
    f = _finding(tmp_path, "multitask-cost", "synthetic-scenes")
    assert f.status == "agrees" and f.values["cost"] == 3.0 and f.thesis["cost"] == pytest.approx(2.0)
    _record(tmp_path, "multitask", "synthetic-scenes", mt(80.0, 70.0))
    assert _finding(tmp_path, "multitask-cost", "synthetic-scenes").status == "disagrees"
    _record(tmp_path, "multitask", "synthetic-scenes", mt(70.0, 80.0))  # multi-task better: no cost at all
    assert _finding(tmp_path, "multitask-cost", "synthetic-scenes").status == "disagrees"

    top = lambda v: {"object": {"M1": {"accuracy_top": v}}}  # noqa: E731
    _record(tmp_path, "fcrn", "synthetic-scenes", top(50.0))
    f = _finding(tmp_path, "random-ground-truth-worse", "synthetic-scenes")
    assert f.status == claims.NOT_RUN and "random_gt=true" in f.text  # the baseline's own record is missing
    rg = {"hypotheses": [1], "split": ["object"], "random_gt": True, "peer": False}
    _record(tmp_path, "fcrn", "synthetic-scenes", top(30.0), params=rg)
    f = _finding(tmp_path, "random-ground-truth-worse", "synthetic-scenes")
    assert f.status == "agrees" and f.thesis == {"largest rectangle": 82.0, "random rectangle": 68.0}
    assert len(f.records) == 2
    _record(tmp_path, "fcrn", "synthetic-scenes", top(60.0), params=rg)
    assert _finding(tmp_path, "random-ground-truth-worse", "synthetic-scenes").status == "disagrees"

    lat = lambda f_, c: _nested({"21RMN.latency_ms.features": f_, "21RMN.latency_ms.classify": c})  # noqa: E731
    _record(tmp_path, "cnn-cv", "synthetic-turntable", lat(1.0, 0.5))
    assert _finding(tmp_path, "cnn-time", "synthetic-turntable").status == "agrees"
    _record(tmp_path, "cnn-cv", "synthetic-turntable", lat(80.0, 2.0))
    assert _finding(tmp_path, "cnn-time", "synthetic-turntable").status == "disagrees"


def test_missing_stale_and_foreign_records_are_not_run(tmp_path):
    f = _finding(tmp_path, "realtime-84", "synthetic-webcam")
    assert f.status == claims.NOT_RUN and "no record realtime__synthetic-webcam__smoke.json" in f.text
    assert f.values == {} and "not run" in f.verdict_text()
    _record(tmp_path, "realtime", "synthetic-webcam", {"accuracy": 90.0}, code="0123456789abcdef")
    f = _finding(tmp_path, "realtime-84", "synthetic-webcam")
    assert f.status == claims.NOT_RUN and "another code version" in f.text and f.values == {}
    other = {**get_config("fast").to_dict(), "params": {}}
    _record(tmp_path, "realtime", "synthetic-webcam", {"accuracy": 90.0}, config=other)
    f = _finding(tmp_path, "realtime-84", "synthetic-webcam")
    assert f.status == claims.NOT_RUN and "another smoke config" in f.text
    _record(tmp_path, "realtime", "synthetic-webcam", {"accuracy": 90.0}, code="0123456789abcdef")
    (claim,) = [c for c in claims.collect() if c.id == "realtime-84"]
    (f,) = claims.evaluate(claims.open_run(tmp_path, "smoke", check_code=False), [claim])
    assert f.status == "agrees" and "from another code version" in f.text  # used, and marked
    (tmp_path / "realtime__synthetic-webcam__smoke.json").write_text("{not json")
    assert "cannot be read" in _finding(tmp_path, "realtime-84", "synthetic-webcam").text


def test_seeds_are_averaged_with_their_spread(tmp_path):
    for seed, acc in ((0, 86.0), (1, 82.0), (2, 88.0)):
        _record(tmp_path, "realtime", "synthetic-webcam", {"accuracy": acc}, seed=seed)
    assert claims.seeds_found(claims.open_run(tmp_path, "smoke")) == [0, 1, 2]
    f = _finding(tmp_path, "realtime-84", "synthetic-webcam", seeds=[0, 1, 2])
    assert f.values["accuracy"] == pytest.approx((86 + 82 + 88) / 3)
    assert f.per_seed == ["agrees", "disagrees", "agrees"] and f.status == "agrees"
    assert f.spread == pytest.approx(3.055, abs=0.01) and f.within_spread is True
    assert "agrees in 2 of the 3 seeds with records" in f.verdict_text() and "over 3 seeds" in f.values_text()
    f = _finding(tmp_path, "realtime-84", "synthetic-webcam", seeds=[0, 5])
    assert "seeds 5 not run" in f.text and "agrees in 1 of the 1 seeds with records" in f.verdict_text()


# ----------------------------------------------------------------------------- the CLI and the README


def test_report_and_compare_on_two_runs(smoke, tmp_path, capsys):
    out = str(smoke["out"])
    assert main(["report", "--results", out, "--profile", "smoke", "--seed", "1"]) == 0
    text = capsys.readouterr().out
    assert "woc-above-boc" in text and "not run" in text and "claims of the thesis that this book checks" in text
    assert main(["report", "--results", out, "--profile", "smoke", "--seed", "1", "--format", "json",
                 "--claim", "realtime-84"]) == 0
    data = json.loads(capsys.readouterr().out)
    (row,) = data["findings"]
    assert row["claim"] == "realtime-84" and row["values"]["accuracy"] == pytest.approx(
        smoke["realtime"][0].metrics["accuracy"])
    assert main(["report", "--results", out, "--profile", "smoke", "--seed", "1", "--format", "markdown"]) == 0
    assert "| claim | section |" in capsys.readouterr().out

    # a second run whose real-time accuracy crosses the rule: the comparison shows the changed verdict
    other = tmp_path / "other"
    shutil.copytree(out, other)
    name = smoke["realtime"][0].filename
    rec = json.loads((other / name).read_text())
    rec["metrics"]["accuracy"] = 99.0 if smoke["realtime"][0].metrics["accuracy"] < 84 else 10.0
    (other / name).write_text(json.dumps(rec))
    assert main(["report", "--compare", out, str(other), "--profile", "smoke", "--seed", "1",
                 "--claim", "realtime-84", "--claim", "woc-above-boc"]) == 0
    text = capsys.readouterr().out
    assert "1 with a different verdict in B than in A" in text and "accuracy" in text
    assert main(["report", "--compare", out, str(other), "--profile", "smoke", "--seed", "1", "--format", "json",
                 "--claim", "realtime-84"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["changed"] == 1 and data["rows"][0]["verdict changed"] == "yes"
    assert main(["report", "--compare", out, str(other), "--profile", "smoke", "--seed", "1", "--format", "markdown",
                 "--claim", "realtime-84"]) == 0
    assert "| claim | dataset |" in capsys.readouterr().out
    assert main(["report", "--results", str(tmp_path / "nowhere")]) == 1
    assert main(["report", "--claim", "no-such-claim"]) == 1


def test_run_with_seeds_writes_one_record_per_seed(tmp_path, capsys):
    assert main(["run", "dataset-summary", "--profile", "smoke", "--seeds", "0,1", "--out", str(tmp_path),
                 "--no-progress"]) == 0
    assert (tmp_path / "dataset-summary__synthetic-turntable__smoke.json").is_file()
    assert (tmp_path / "dataset-summary__synthetic-turntable__smoke__seed=1.json").is_file()
    assert "visgrasp report" in capsys.readouterr().out
    assert main(["run", "dataset-summary", "--seeds", "a,b"]) == 1


def test_readme_lists_every_claim_of_the_registry():
    text = (ROOT / "README.md").read_text()
    block = text[text.index(claims.README_START):text.index(claims.README_END)]
    lines = [line for line in block.splitlines() if line.startswith("| ") and not line.startswith("| claim |")]
    listed = [line.split(" | ")[:3] for line in lines]
    expected = [[f"| {c.statement}", c.section, c.rule.describe()] for c in claims.collect()]
    assert listed == expected, "README's claims list is stale: python -m visgrasp_lite.claims README.md --results DIR"
    for line in lines:
        verdicts = line.rsplit(" | ", 1)[-1].rstrip(" |")
        assert all(v.split(": ")[-1] in claims.STATUSES for v in verdicts.split("; ")), line


def test_every_claim_holds_on_the_thesis_own_numbers():
    """Decided on the thesis's values (where it gives one for every quantity the rule reads),
    each claim agrees: a rule that contradicts the thesis it encodes would fail here."""
    checked = 0
    for c in claims.collect():
        values = {}
        for q in c.quantities:
            t = q.thesis.get("synthetic-turntable", q.thesis.get("coil100")) if isinstance(q.thesis, dict) else q.thesis
            values[q.name] = t
        if any(values.get(n) is None for n in c.rule.names()):
            continue
        holds, _, text = c.rule.decide(values)
        assert holds is True, f"{c.id}: {text}"
        checked += 1
    assert checked >= 12  # the others take the thesis's value from the record's own thesis entries


def test_not_above_and_largest_gain_flip(tmp_path):
    fu = lambda a3, a11: _nested({"boc.A3.accuracy": a3, "boc.A1-1.accuracy": a11})  # noqa: E731
    _record(tmp_path, "fusion", "synthetic-scenes", fu(70.0, 75.0))
    assert _finding(tmp_path, "depth-not-helping-a3", "synthetic-scenes").status == "agrees"
    _record(tmp_path, "fusion", "synthetic-scenes", fu(80.0, 75.0))
    assert _finding(tmp_path, "depth-not-helping-a3", "synthetic-scenes").status == "disagrees"

    def fcrn(shape_gain, image_gain, object_gain):
        return _nested({"shape.M5.accuracy_top": 50 + shape_gain, "shape.M1.accuracy_top": 50.0,
                        "image.M5.accuracy_top": 60 + image_gain, "image.M1.accuracy_top": 60.0,
                        "object.M5.accuracy_top": 55 + object_gain, "object.M1.accuracy_top": 55.0})

    _record(tmp_path, "fcrn", "synthetic-scenes", fcrn(12.0, 8.0, 10.0))
    f = _finding(tmp_path, "largest-gain-between-shapes", "synthetic-scenes")
    assert f.status == "agrees" and f.values["largest other gain"] == pytest.approx(10.0)
    assert f.thesis["gain between shapes"] == pytest.approx(85.3 - 73.7)
    _record(tmp_path, "fcrn", "synthetic-scenes", fcrn(9.0, 8.0, 10.0))
    assert _finding(tmp_path, "largest-gain-between-shapes", "synthetic-scenes").status == "disagrees"


@pytest.mark.parametrize("default_skips", [True, False], ids=["skips-by-default", "no-skips-by-default"])
def test_skips_claim_reads_whichever_record_has_the_skips(tmp_path, default_skips):
    """fast and smoke train with skips and switch them off in a variant; full the other way round."""
    def rec(acc, skips):
        return {"image": {"M1": {"accuracy_top": acc}}, "protocol": {"skips": skips}}

    m1 = {"hypotheses": [1], "split": ["image"], "peer": False}
    _record(tmp_path, "fcrn", "synthetic-scenes", rec(40.0 if default_skips else 45.0, default_skips))
    _record(tmp_path, "fcrn", "synthetic-scenes", rec(45.0 if default_skips else 40.0, not default_skips),
            params={**m1, "skips": not default_skips})
    f = _finding(tmp_path, "skips-cost", "synthetic-scenes")
    assert f.values == {"without skips": 45.0, "with skips": 40.0} and f.status == "agrees"
    assert len(f.records) == 2


def test_real_datasets_are_listed_when_found_or_run(tmp_path, monkeypatch):
    (claim,) = [c for c in claims.collect() if c.id == "realtime-84"]
    (woc,) = [c for c in claims.collect() if c.id == "woc-above-boc"]
    monkeypatch.delenv("VISGRASP_COIL100", raising=False)
    monkeypatch.delenv("VISGRASP_ALOI", raising=False)
    run = claims.open_run(tmp_path, "smoke")
    assert [f.dataset for f in claims.evaluate(run, [woc])] == ["synthetic-turntable"]  # no real dataset found
    monkeypatch.setenv("VISGRASP_COIL100", str(tmp_path))  # located, not run: listed as not run
    fs = claims.evaluate(run, [woc])
    assert [f.dataset for f in fs] == ["synthetic-turntable", "coil100"]
    assert all(f.status == claims.NOT_RUN for f in fs)
    assert [f.dataset for f in claims.evaluate(run, [claim])] == ["synthetic-webcam"]


def test_rules_at_their_edges():
    """A range includes its ends; among_best holds exactly at its margin; at_least and at_most
    hold on equal values; above with a margin holds when the difference meets it."""
    within = claims.Rule("within", "a", low=2.0, high=3.0)
    assert [within.decide({"a": x})[0] for x in (2.0, 3.0, 1.99, 3.01)] == [True, True, False, False]
    best = claims.Rule("among_best", "a", margin=1.0, among=("a", "b", "c"))
    assert best.decide({"a": 9.0, "b": 10.0, "c": 5.0})[0] is True
    assert best.decide({"a": 8.75, "b": 10.0, "c": 5.0})[0] is False
    assert claims.Rule("at_least", "a", value=84.0).decide({"a": 84.0})[0] is True
    assert claims.Rule("at_most", "a", value=84.0).decide({"a": 84.0})[0] is True
    assert claims.Rule("above", "a", "b", margin=2.0).decide({"a": 12.0, "b": 10.0})[0] is True
    assert claims.Rule("above", "a", "b").decide({"a": 10.0, "b": 10.0})[0] is False
    assert claims.Rule("within", "a", low=0.0, high=1.0).decide({"a": None})[0] is None
