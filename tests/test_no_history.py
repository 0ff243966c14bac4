"""The README, the docs, the tutorials, the package, the benchmarks and the tests describe the project as it is: no text in them
narrates how or when it was worked on (sessions, numbered runs, issue numbers). Git keeps the history."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

_ORDINAL = ("first|second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth|eleventh|twelfth|thirteenth|"
            "fourteenth|fifteenth|sixteenth|seventeenth|eighteenth|nineteenth|twentieth|twenty-\\w+|thirtieth|"
            "\\d+(?:st|nd|rd|th)")

#: (what it is, pattern); matched case-insensitively on each line joined with the next one
PATTERNS = [
    ("an ordinal run or session", rf"\b(?:{_ORDINAL})[\s-]+(?:runs?|sessions?)\b"),
    ("a session relative to another", r"\b(?:this|previous|earlier|next|later|last)\s+sessions?\b"),
    ("a numbered session", r"\bsessions?[\s-]+\d+"),
    ("a numbered stop", r"\bstop\s+\d+"),
    ("an issue number", r"\bissues?\s*#?\s*\d+"),
    ("an issue reference", r"(?<![\w&'\"/#])#\d+\b(?![0-9a-fA-F])"),
    ("the issue's", r"\bthe issue'?s\b"),
]
_COMPILED = [(what, re.compile(p, re.I)) for what, p in PATTERNS]


def _files():
    yield ROOT / "README.md"
    yield from sorted((ROOT / "docs").rglob("*.md"))
    yield ROOT / "docs" / "conf.py"
    yield from sorted((ROOT / "tutorials").glob("*.md"))
    yield from sorted((ROOT / "tutorials").glob("*.ipynb"))
    yield from sorted((ROOT / "sphlab").rglob("*.py"))
    yield from sorted((ROOT / "benchmarks").glob("*.py"))
    # the tests' docstrings and reasons are read as documentation too; this file quotes the phrases it looks for
    yield from sorted(p for p in (ROOT / "tests").glob("*.py") if p.name != Path(__file__).name)


def _lines(path: Path):
    """(label, line) pairs: a notebook's cells line by line, every other file as it is."""
    if path.suffix == ".ipynb":
        for k, cell in enumerate(json.loads(path.read_text(encoding="utf-8"))["cells"]):
            src = cell["source"] if isinstance(cell["source"], str) else "".join(cell["source"])
            for i, line in enumerate(src.splitlines(), 1):
                yield f"cell {k} line {i}", line
    else:
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            yield str(i), line


def find_history(path: Path, root: Path = ROOT) -> list[str]:
    """``path:line: what: text`` for every match; a phrase broken over two lines (comment markers dropped) is
    reported at its first line."""
    rows = list(_lines(path))
    hits = []
    for n, (label, line) in enumerate(rows):
        nxt = rows[n + 1][1].strip().lstrip("#*>\"' ").strip() if n + 1 < len(rows) else ""
        joined = f"{line} {nxt}"
        for what, pat in _COMPILED:
            m = pat.search(joined)
            if m and m.start() < len(line):
                hits.append(f"{path.relative_to(root)}:{label}: {what}: {line.strip()[:120]}")
                break
    return hits


@pytest.mark.parametrize("text, caught", [
    ("as the fourteenth run showed", True),
    ("(docs/dynamic_contact_angle.md, twelfth\n    # run)", True),
    ("measured in the previous session", True),
    ("see issue #5, item 5", True),
    ("fixed in #12.", True),
    ("the issue's criterion", True),
    ("end of session 2", True),
    ("a second run of the same command", True),          # strict: say "a repeated run"
    ("colour '#1f77b4' and '#000000'", False),
    ("a warning is issued once", False),
    ("the first layer of liquid; run it twice", False),
    ("# 3 layers next to the wall", False),
])
def test_the_patterns_catch_history_and_pass_plain_text(tmp_path, text, caught):
    f = tmp_path / "x.md"
    f.write_text(text + "\n")
    assert bool(find_history(f, root=tmp_path)) is caught, text


def test_no_history_narrative():
    hits = [h for path in _files() if path.is_file() for h in find_history(path)]
    assert not hits, "history narrative (git keeps the history; describe the project as it is):\n" + "\n".join(hits)
