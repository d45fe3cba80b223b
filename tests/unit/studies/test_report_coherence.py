"""The report cannot contradict itself: every number a verdict names, each table cell,
the value each heat-map cell is drawn from and summary.json are the same float, each
printed string parses back to it at its printed precision, and ``resolved`` and the
three counts of each verdict follow from the rows."""

import json
import re

import numpy as np
import pytest

from cosim.studies import figures, report
from cosim.studies.deviation import RESOLUTION


def _rows(summary):
    for s, b in summary["scenarios"].items():
        for m, r in b["models"].items():
            yield s, b, m, r


def test_summary_json_is_the_comparison(default_suite):
    on_disk = json.loads((default_suite.out_dir / "summary.json").read_text())
    assert on_disk["scenarios"] == json.loads(json.dumps(default_suite.scenarios))
    assert on_disk["verdicts"] == default_suite.verdicts()


def test_resolved_is_one_rule(default_suite):
    for s, b, m, r in _rows(default_suite.summary()):
        if "max_dev_m" not in r:
            continue
        if m == b["reference"]:
            assert r["resolved"] is None and r["max_dev_m"] == 0.0
            continue
        unc, cu = r["reference_uncertainty_m"], r["coupling_uncertainty_m"]
        assert r["resolved"] is ((unc is None and cu is None) or r["max_dev_m"] >= RESOLUTION
                                 * ((unc or 0.0) + (cu or 0.0))), (s, m)
        # the error bar is taken over the row's own window, which ends no later than
        # the reference's
        assert r["window_s"][1] <= b["window_s"][1] + 1e-12, (s, m)


_CELL = re.compile(r"([\w.:/-]+) \(([0-9.e+-]+) mm\)")


def _listed(text: str, after: str) -> dict:
    """scenario -> printed mm of the first "(...)" list after ``after`` in ``text``."""
    i = text.index(after) + len(after)
    if not text[i:].startswith(" ("):
        return {}
    depth, j = 0, i + 1
    for j in range(i + 1, len(text)):
        depth += {"(": 1, ")": -1}.get(text[j], 0)
        if depth == 0:
            break
    return {s: float(v) for s, v in _CELL.findall(text[i + 2:j])}


def test_every_number_in_a_verdict_is_its_cell(default_suite):
    c, tol = default_suite, default_suite.tol
    summary = c.summary()
    band = f"{tol * 1e3:g} mm"
    for m, sentence in summary["verdicts"].items():
        within, beyond, unresolved, failed = [], {}, [], []
        pwithin, pbeyond, pn = [], {}, 0
        for s, b, name, r in _rows(summary):
            if name != m:
                continue
            if m != b["reference"]:
                if "max_dev_m" not in r:
                    failed.append(s)
                elif not (r["max_dev_m"] >= RESOLUTION * ((r["reference_uncertainty_m"] or 0)
                                                          + (r["coupling_uncertainty_m"] or 0))):
                    unresolved.append(s)
                elif r["max_dev_m"] <= tol:
                    within.append(s)
                else:
                    beyond[s] = r["max_dev_m"]
            p = b.get("physical") or {}
            if p.get("outcome") is not None and p["plant"] != m:
                pn += 1
                v = r.get("physical_max_dev_m")
                if v is not None and v <= tol:
                    pwithin.append(s)
                elif v is not None:
                    pbeyond[s] = v
        n = len(within) + len(beyond) + len(unresolved) + len(failed)
        if n:
            head = (f"within {band} of the rolling reference in {len(within)} of {n} "
                    f"scenarios, beyond it in {len(beyond)}")
            assert head in sentence, (m, sentence)
            assert f", not resolved in {len(unresolved)}" in sentence, (m, sentence)
            printed = _listed(sentence, head)
            assert printed.keys() == beyond.keys(), (m, sentence)
            for s, v in beyond.items():  # the printed figure is the row's, rounded
                assert printed[s] == float(f"{v * 1e3:.3g}"), (m, s)
                assert printed[s] == pytest.approx(v * 1e3, rel=5e-3)
        else:
            assert "of the rolling reference in" not in sentence
        if pn:
            head = (f"within {band} of the physical ball in {len(pwithin)} of {pn}, "
                    f"beyond it in {len(pbeyond)}")
            assert head in sentence, (m, sentence)
            printed = _listed(sentence, head)
            assert printed.keys() == pbeyond.keys(), (m, sentence)
            for s, v in pbeyond.items():
                assert printed[s] == float(f"{v * 1e3:.3g}"), (m, s)
        # a verdict names no other figure: every "(x mm)" in it is one of these cells
        named = {(s, float(v)) for s, v in _CELL.findall(sentence)}
        cells = {(s, float(f"{v * 1e3:.3g}")) for s, v in (*beyond.items(), *pbeyond.items())}
        assert named <= cells, (m, named - cells)


def test_every_table_cell_and_figure_cell_is_the_rows_float(default_suite):
    summary = default_suite.summary()
    md = (default_suite.out_dir / "report.md").read_text()
    for s, b in summary["scenarios"].items():
        section = md.split(f"\n## {s}\n", 1)[1].split("\n## ", 1)[0]
        lines = section.splitlines()
        first = next(i for i, line in enumerate(lines) if line.startswith("| "))
        table = []  # the first table of the section: the rows
        for line in lines[first:]:
            if not line.startswith("|"):
                break
            table.append(line)
        header = [h.strip() for h in table[0].strip("|").split("|")]
        assert header[1] == "max_dev_m [m]"
        at = {h: header.index(h) for h in ("physical_max_dev_m [m]",
                                           "coupling_uncertainty_m [m]")}
        cells = {line.strip("|").split("|")[0].strip(): [x.strip() for x in
                                                         line.strip("|").split("|")]
                 for line in table[1:] if not line.startswith("|---")}
        for m, r in b["models"].items():
            if "max_dev_m" not in r:
                continue
            row = cells[m]
            assert float(row[1]) == float(f"{r['max_dev_m']:.3e}"), (s, m)
            assert row[1] == report.fmt_m(r["max_dev_m"])
            for key, col in (("physical_max_dev_m", "physical_max_dev_m [m]"),
                             ("coupling_uncertainty_m", "coupling_uncertainty_m [m]")):
                if r.get(key) is not None:
                    assert float(row[at[col]]) == float(f"{r[key]:.3e}"), (s, m, key)
                else:
                    assert row[at[col]] == "-"
    for key, _ in figures.PANELS:
        names, models, values = figures.cell_values(summary["scenarios"], key)
        for i, s in enumerate(names):
            for j, m in enumerate(models):
                r = summary["scenarios"][s]["models"].get(m, {})
                if np.isnan(values[i, j]):
                    assert r.get(key) is None or m == summary["scenarios"][s]["reference"] \
                        or m == (summary["scenarios"][s].get("physical") or {}).get("plant")
                    continue
                assert values[i, j] == r[key], (key, s, m)   # the same float
                label = figures.cell_label(values[i, j])
                assert float(label) == float(f"{r[key]:.0e}")


def test_the_physical_ball_is_said_where_it_lifts_off(default_suite):
    """The issue's seven lift-off scenarios: each section opens with what the physical
    ball does, in the words the table's figures come from."""
    md = (default_suite.out_dir / "report.md").read_text()
    lifted = []
    for s, b in default_suite.scenarios.items():
        p = b.get("physical")
        if b["reference"] == "beam":
            assert p is None
            continue
        assert p is not None and p["outcome"] is not None, s
        ref = b["models"][b["reference"]]
        if ref["status"] in ("contact-lost", "slip"):
            lifted.append(s)
            assert p["outcome"] != "rolls", s
        section = md.split(f"\n## {s}\n", 1)[1]
        assert section.lstrip().startswith(report.physical_words(p)), s
    assert len(lifted) >= 7
