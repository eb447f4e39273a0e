"""The docs state the verdicts the claims table holds (netfem.analysis.findings_summary)."""

from pathlib import Path

import pytest

from netfem.analysis.findings_summary import (BEGIN, END, check_document, findings_block, read_claims,
                                              replace_block)

REPO = Path(__file__).resolve().parents[1]

CLAIMS = """# The paper's findings, checked

| § | finding | paper | measured here | criterion | verdict |
|---|---|---|---|---|---|
| 3.1 | Stress rises. | Fig. 2 | 1 \\| 2 | rising | **reproduced** |
| 3.1 | The network's ν* exceeds 0.5. | Fig. 4b | 0.86 | > 0.5 | **reproduced** |
| 3.2 | Pressure lowers ν*. | Fig. 7 | 0.86 → 0.81 | lower | **not reproduced** |

## Sensitivity to the calibration target

| § | finding | verdict at the study's target | verdict by target (kPa) |
|---|---|---|---|
| 3.1 | Stress rises. | **not reproduced** | x |
"""


def test_the_findings_table_is_read_and_the_block_made_from_it():
    rows = read_claims(CLAIMS)
    assert [(r.section, r.verdict) for r in rows] == [("3.1", "reproduced"), ("3.1", "reproduced"),
                                                      ("3.2", "not reproduced")]
    block = findings_block(rows, "claims.md")
    assert block.startswith(BEGIN) and block.endswith(END)
    assert "**2 of 3 reproduced**" in block
    # the asterisk of ν* is escaped inside the emphasis
    assert "- §3.2: *Pressure lowers ν\\*.*" in block and "Stress rises" not in block
    with pytest.raises(ValueError, match="no findings table"):
        read_claims("# nothing here\n")


def test_a_document_that_states_another_verdict_fails():
    rows = read_claims(CLAIMS)
    doc = replace_block(f"intro\n\n{BEGIN}\n{END}\n\nThe study reproduces 2 of the 3.\n", rows, "claims.md")
    assert check_document(doc, rows, "claims.md") == []
    # a stale count in the prose
    stale = doc.replace("reproduces 2 of the 3", "reproduces 3 of the 3")
    assert check_document(stale, rows, "claims.md") == [
        "'reproduces 3 of the 3' states 3 of 3; the table holds 2 of 3"]
    assert check_document(doc.replace("2 of the 3", "2 of 3 findings reproduced") + "1 of 3 reproduced", rows,
                          "claims.md") == ["'1 of 3 reproduced' states 1 of 3; the table holds 2 of 3"]
    # a block edited by hand, or none at all
    edited = doc.replace("- §3.2: *Pressure lowers ν\\*.*", "- §3.2: *Pressure raises ν\\*.*")
    assert check_document(edited, rows, "claims.md") == [
        "the findings block differs from the claims table (regenerate it)"]
    assert check_document("no block", rows, "claims.md")[0].startswith("no generated findings block")


@pytest.mark.parametrize("doc, link", [("README.md", "docs/paper-study/claims.md"),
                                       ("docs/paper-study/README.md", "claims.md")])
def test_the_docs_say_what_the_paper_studys_claims_table_says(doc, link):
    rows = read_claims((REPO / "docs" / "paper-study" / "claims.md").read_text(encoding="utf-8"))
    assert check_document((REPO / doc).read_text(encoding="utf-8"), rows, link) == []
