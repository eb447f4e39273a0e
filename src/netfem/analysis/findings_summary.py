"""The findings' verdicts as the docs state them, made from the claims table and checked against it.

A document that summarises the claims (the README's findings section, docs/paper-study/README.md) holds a
block between ``<!-- findings:begin -->`` and ``<!-- findings:end -->`` that :func:`findings_block` makes from
``claims.md``: the counts and the findings not reproduced, in the paper's words. Prose around the block may
explain a verdict but must not state another count: :func:`check_document` fails a document whose block
differs from the table's or whose text gives a count ("N of M reproduced") the table does not hold.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

BEGIN, END = "<!-- findings:begin -->", "<!-- findings:end -->"
_COUNTS = (re.compile(r"\b(\d+) of (?:its |the |all )?(\d+)(?: findings| rows)?,? (?:are |were )?reproduced\b"),
           re.compile(r"\breproduc(?:es|ed|ing) (\d+) of (?:its |the |all )?(\d+)\b"))


@dataclass(frozen=True)
class Finding:
    section: str
    finding: str
    verdict: str


def read_claims(text: str) -> list[Finding]:
    """The rows of the findings table of a ``claims.md`` (the first table: § | finding | … | verdict)."""
    rows, in_table = [], False
    for line in text.splitlines():
        if line.startswith("| § | finding |"):
            in_table = True
            continue
        if in_table:
            if not line.startswith("|"):
                break
            if line.startswith("|---"):
                continue
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            rows.append(Finding(cells[0], cells[1].replace("\\|", "|"), cells[-1].strip("*")))
    if not rows:
        raise ValueError("no findings table (a header '| § | finding | …') in the claims text")
    return rows


def _escape(text: str) -> str:
    """Markdown-safe inside an emphasis: the asterisk of ν* escaped."""
    return text.replace("*", "\\*")


def counts(rows: list[Finding]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in rows:
        out[r.verdict] = out.get(r.verdict, 0) + 1
    return out


def findings_block(rows: list[Finding], claims_link: str) -> str:
    """The generated block: counts, then each finding not reproduced (and not run) with its section."""
    n = counts(rows)
    lines = [BEGIN, f"**{n.get('reproduced', 0)} of {len(rows)} reproduced** ([{claims_link}]({claims_link}): "
             "the measured numbers, the criterion and the test of each).", ""]
    for verdict in ("not reproduced", "not run"):
        chosen = [r for r in rows if r.verdict == verdict]
        if chosen:
            lines.append(f"{verdict.capitalize()} ({len(chosen)}):")
            lines += [f"- §{r.section}: *{_escape(r.finding)}*" for r in chosen]
            lines.append("")
    lines.append(END)
    return "\n".join(lines)


def check_document(text: str, rows: list[Finding], claims_link: str) -> list[str]:
    """What in ``text`` disagrees with the claims table: a missing or stale generated block, or a count of
    reproduced findings the table does not hold. Empty when the document says what the table says."""
    problems = []
    if BEGIN not in text or END not in text:
        problems.append(f"no generated findings block ({BEGIN} … {END})")
    else:
        block = text[text.index(BEGIN): text.index(END) + len(END)]
        if block != findings_block(rows, claims_link):
            problems.append("the findings block differs from the claims table (regenerate it)")
    n_rep, n = counts(rows).get("reproduced", 0), len(rows)
    outside = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), "", text, flags=re.S)
    for pattern in _COUNTS:
        for m in pattern.finditer(outside):
            if (int(m.group(1)), int(m.group(2))) != (n_rep, n):
                problems.append(f"'{m.group(0)}' states {m.group(1)} of {m.group(2)}; the table holds {n_rep} of "
                                f"{n}")
    return problems


def replace_block(text: str, rows: list[Finding], claims_link: str) -> str:
    """``text`` with its generated block made anew from ``rows`` (ValueError without a block)."""
    if BEGIN not in text or END not in text:
        raise ValueError(f"no generated findings block ({BEGIN} … {END}) to replace")
    a, b = text.index(BEGIN), text.index(END) + len(END)
    return text[:a] + findings_block(rows, claims_link) + text[b:]
