"""docs/contraction-study says what its tables say: the verdict of every finding in the README's results
table is the verdict of the committed claims.md (made by `netfem claims` from the study's run), and the
count of findings that hold is the table's."""

import re
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs" / "contraction-study"
WORDS = {0: "None", 1: "One", 2: "Two", 3: "Three", 4: "Four", 5: "Five", 6: "Six", 7: "Seven"}


def _verdicts(text: str, section: str | None = None) -> dict[str, str]:
    """{finding id: verdict} of a Markdown table whose rows start with "| C<k> |"; the verdict is the column
    that is one of the verdict words."""
    if section is not None:
        text = text[text.index(section):]
        text = text[: text.find("\n## ", 1)] if "\n## " in text[1:] else text
    out = {}
    for line in text.splitlines():
        m = re.match(r"\| (C\d) \|", line)
        if m:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            verdict = [c for c in cells if c in ("reproduced", "not reproduced", "measured", "not evaluable")]
            assert len(verdict) == 1, line
            out[m.group(1)] = verdict[0]
    return out


def test_the_readme_results_table_holds_the_claims_tables_verdicts():
    claims = _verdicts((DOCS / "claims.md").read_text(encoding="utf-8"))
    readme = (DOCS / "README.md").read_text(encoding="utf-8")
    assert claims and _verdicts(readme, "## Results") == claims
    held = sum(v == "reproduced" for v in claims.values())
    criteria = sum(v != "measured" for v in claims.values())
    assert f"{WORDS[held]} of the {WORDS[criteria].lower()} findings with a criterion hold" in readme.replace("\n", " ")
