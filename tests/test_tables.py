"""Tests of netfem.analysis.tables: exact CSV round trip, readable Markdown, atomic files."""

from __future__ import annotations

import csv

import pytest

from netfem.analysis.statistics import bonferroni_pairwise, mean_ci, one_way_anova, t_test_unpaired
from netfem.analysis.tables import markdown_table, rows_as_dicts, write_table_csv, write_table_markdown


def _rows():
    return [
        {"matrix": "network", "quantity": "nu*", "comparison": "5% vs 0%",
         **t_test_unpaired([0.61, 0.58, 0.66], [0.60, 0.57, 0.62]).as_dict()},
        {"matrix": "network", "quantity": "nu*", "comparison": "15% vs 0%",
         **t_test_unpaired([0.71, 0.69, 0.74], [0.60, 0.57, 0.62]).as_dict()},
    ]


def test_csv_round_trips_every_value_exactly(tmp_path):
    rows = _rows()
    path = tmp_path / "stats" / "fig4.csv"
    write_table_csv(rows, path)
    with open(path, newline="") as fh:
        back = list(csv.DictReader(fh))
    assert len(back) == len(rows)
    assert list(back[0]) == list(rows[0])  # header = keys in order
    for r, b in zip(rows, back):
        for k, v in r.items():
            if isinstance(v, bool):
                assert b[k] == ("true" if v else "false")
            elif isinstance(v, float):
                assert float(b[k]) == v  # repr round trip: bit-exact
            else:
                assert b[k] == str(v)


def test_csv_union_of_columns_and_missing_cells(tmp_path):
    path = tmp_path / "mixed.csv"
    write_table_csv([{"a": 1, "b": 2.5}, {"a": 3, "c": "x"}], path)
    with open(path, newline="") as fh:
        back = list(csv.reader(fh))
    assert back == [["a", "b", "c"], ["1", "2.5", ""], ["3", "", "x"]]


def test_writes_are_atomic_and_leave_no_temporary_files(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("old\n")
    write_table_csv(_rows(), path)
    write_table_markdown(_rows(), tmp_path / "t.md", title="Fig. 4")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv", "t.md"]
    assert path.read_text().startswith("matrix,quantity,comparison,statistic")
    # a writer that fails half-way (a cell that cannot be formatted, after the header and
    # the first row were written) leaves the previous file untouched and no temporary behind
    class Unprintable:
        def __str__(self):
            raise RuntimeError("cannot format")

    with pytest.raises(RuntimeError, match="cannot format"):
        write_table_csv([{"a": 1}, {"a": Unprintable()}], path)
    assert path.read_text().startswith("matrix,quantity")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv", "t.md"]


def test_markdown_table_is_well_formed_and_marks_significance():
    rows = _rows()
    md = markdown_table(rows)
    lines = md.strip().split("\n")
    assert len(lines) == 2 + len(rows)  # header, separator, one line per row
    ncols = lines[0].count(" | ") + 1
    assert all(line.startswith("|") and line.endswith("|") for line in lines)
    assert all(line.count("|") == ncols + 1 for line in lines[2:])
    header = [h.strip() for h in lines[0].strip("|").split("|")]
    assert header[:3] == ["matrix", "quantity", "comparison"]  # labels first
    assert "mean_a ± 95% CI" in header and "diff [95% CI]" in header and "p" in header
    p_col = header.index("p")
    for r, line in zip(rows, lines[2:]):
        cell = [c.strip() for c in line.strip("|").split("|")][p_col]
        assert cell.endswith("*") == r["significant"]
        assert cell.rstrip(" *") == f"{r['p_value']:.3g}"
    # the merged mean ± CI cell carries both numbers
    m_col = header.index("mean_a ± 95% CI")
    cell = [c.strip() for c in lines[2].strip("|").split("|")][m_col]
    assert cell == f"{rows[0]['mean_a']:.4g} ± {rows[0]['half_width_a']:.4g}"
    assert [r["significant"] for r in rows] == [False, True]  # the fixture covers both cases


def test_markdown_of_every_result_type_and_escaping():
    g = {"10x cell": [0.61, 0.64, 0.66], "equal": [0.57, 0.58, 0.60], "10x matrix": [0.55, 0.56, 0.53]}
    md_anova = markdown_table([{"cell": "incompressible", **one_way_anova(g).as_dict()}])
    assert "| F |" in md_anova and "df_within" in md_anova
    md_pairs = markdown_table(bonferroni_pairwise(g))
    assert md_pairs.count("\n") == 2 + 3 and "p (unadjusted)" in md_pairs
    md_ci = markdown_table([{"case": "a|b", **mean_ci([1, 2, 4]).as_dict()}])
    assert "a\\|b" in md_ci and "mean ± 95% CI" in md_ci
    assert markdown_table([{"x": float("nan")}]).strip().endswith("| n/a |")
    with pytest.raises(ValueError, match="empty"):
        markdown_table([])


def test_rows_accept_result_objects_and_reject_others():
    r = t_test_unpaired([1, 2, 3], [4, 5, 9])
    assert rows_as_dicts([r]) == [r.as_dict()]
    with pytest.raises(ValueError, match=r"rows\[1\]"):
        rows_as_dicts([{"a": 1}, 42])


def test_markdown_file_has_title_caption_and_legend(tmp_path):
    path = tmp_path / "fig7.md"
    write_table_markdown(_rows(), path, title="Fig. 7", caption="ν* at 10 % stretch")
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# Fig. 7\n")
    assert "ν* at 10 % stretch" in text
    assert markdown_table(_rows()) in text
    assert "\\* p < 0.05" in text
