"""What the notebooks *say*: exercises come with solutions, numbers in the text are computed.

The rules, for every numbered notebook (``notebooks/[0-9][0-9]_*.ipynb``):

1. **Every exercise has a solution.** A markdown cell containing "Try this" states the task
   and an *expected answer* (``*Expected answer:*``), and the very next cell is a code cell
   tagged ``solution`` whose source is collapsed (``metadata.jupyter.source_hidden = true``;
   the tag ``hide-input`` collapses it on the documentation site too). nbval runs it with the
   rest of the notebook, so a solution that no longer gives the expected answer (its
   ``assert``) fails the suite.
2. **Numbers in the text are computed, or not typed.** A number with a unit in a markdown
   cell (``16 mm``, ``±200 ms``, ``0.5 s``, ``6 Hz``, ``95 %``, ``3 ×``) must be a value the
   notebook's code uses: it must occur as a numeric literal in a code cell, in the same or an
   SI-scaled unit (``30 ms`` matches ``0.030``; ``20 cm`` matches ``0.20``; ``10 %`` matches
   ``0.1``). Results are printed by code, not typed into sentences. Number words with
   "times" (``three times less precise``) are never allowed: print the ratio instead.
   Exempt: inline code and code blocks (they quote code), maths (``$...$``), link targets,
   and numbers without a unit (years, figure numbers, notebook numbers).
3. **Every notebook ends with "What to explore next"**, with a previous/next line linking the
   previous notebook and the next one (a next notebook still listed as not yet converted —
   one that just landed — need not be linked yet).

Notebooks not yet converted to these rules are listed in ``NOT_YET_CONVERTED`` (their owners
remove them as they convert them); each listed notebook must still break a rule (a strict
xfail), so the list can only shrink.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))

#: Notebooks that do not follow the rules yet (issue 15), by number (all are converted now; a
#: new notebook may be listed here until it is). Remove a number once its notebook passes.
NOT_YET_CONVERTED: set[str] = set()

UNITS = {
    # unit: the scale factors by which a code literal may express it
    "mm": (1, 1e-3),
    "cm": (1, 1e-2),
    "m": (1,),
    "km": (1, 1e3),
    "ms": (1, 1e-3),
    "s": (1,),
    "min": (1, 60),
    "Hz": (1,),
    "kHz": (1, 1e3),
    "m/s": (1,),
    "%": (1, 1e-2),
    "kg": (1,),
    "N": (1,),
    "×": (1,),
}
QUANTITY = re.compile(
    r"(?<![\w.])(\d{1,3}(?:,\d{3})+|\d+(?:\.\d+)?)\s?"
    r"(m/s|kHz|Hz|mm|cm|km|ms|min|kg|%|×|m|s|N)(?![\w/²³])"
)
TIMES = re.compile(
    r"\b(two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|twenty|thirty|forty|fifty"
    r"|hundred|thousand)\s+times\b",
    re.I,
)
LITERAL = re.compile(r"(?<![\w.])(\d+\.\d*|\.\d+|\d+)(?:[eE]([-+]?\d+))?")


def _prose(markdown: str) -> str:
    """The markdown without what rule 2 exempts."""
    text = re.sub(r"```.*?```", " ", markdown, flags=re.S)
    text = re.sub(r"\$\$.*?\$\$|\$[^$]+\$", " ", text, flags=re.S)
    text = re.sub(r"`[^`]*`", " ", text)
    text = re.sub(r"\]\([^)]*\)", "]", text)
    return re.sub(r"<!--.*?-->", " ", text, flags=re.S)


def _code_literals(nb) -> list[float]:
    values = []
    for cell in nb.cells:
        if cell.cell_type == "code":
            for mantissa, exponent in LITERAL.findall(cell.source):
                values.append(float(mantissa) * 10 ** int(exponent or 0))
    return values


def typed_numbers(nb) -> list[str]:
    """Numbers with units in the markdown that no code literal accounts for (rule 2)."""
    literals = _code_literals(nb)
    problems = []
    for k, cell in enumerate(nb.cells):
        if cell.cell_type != "markdown":
            continue
        prose = _prose(cell.source)
        for word in TIMES.findall(prose):
            problems.append(f"cell {k}: '{word} times' (print the ratio instead)")
        for number, unit in QUANTITY.findall(prose):
            value = float(number.replace(",", ""))
            wanted = [value * scale for scale in UNITS[unit]]
            if not any(abs(w - lit) <= 1e-9 * max(1.0, abs(w)) for w in wanted for lit in literals):
                problems.append(f"cell {k}: '{number} {unit}' is not a value the code uses")
    return problems


def missing_solutions(nb) -> list[str]:
    """Exercises without an expected answer or a collapsed solution right after (rule 1)."""
    problems = []
    for k, cell in enumerate(nb.cells):
        if cell.cell_type != "markdown" or "Try this" not in cell.source:
            continue
        if "*Expected answer:*" not in cell.source:
            problems.append(f"cell {k}: a 'Try this' without '*Expected answer:*'")
        following = nb.cells[k + 1] if k + 1 < len(nb.cells) else None
        if following is None or following.cell_type != "code":
            problems.append(f"cell {k}: a 'Try this' not followed by a solution code cell")
            continue
        if "solution" not in following.metadata.get("tags", []):
            problems.append(f"cell {k + 1}: the solution cell is not tagged 'solution'")
        if following.metadata.get("jupyter", {}).get("source_hidden") is not True:
            problems.append(f"cell {k + 1}: the solution cell is not collapsed")
    if not any(c.cell_type == "markdown" and "Try this" in c.source for c in nb.cells):
        problems.append("no 'Try this' exercise")
    return problems


def missing_navigation(nb, path: Path) -> list[str]:
    """The closing cell and its previous/next links (rule 3)."""
    last = nb.cells[-1]
    if last.cell_type != "markdown" or not last.source.startswith("## What to explore next"):
        return ["the last cell is not '## What to explore next'"]
    problems = []
    index = NOTEBOOKS.index(path)
    line = next((ln for ln in last.source.splitlines() if "previous" in ln and "next" in ln), "")
    if not line:
        problems.append("no 'previous … next' line")
    if index > 0 and f"({NOTEBOOKS[index - 1].name})" not in line:
        problems.append(f"no link to the previous notebook {NOTEBOOKS[index - 1].name}")
    if index + 1 < len(NOTEBOOKS):
        following = NOTEBOOKS[index + 1]
        if following.name[:2] not in NOT_YET_CONVERTED and f"({following.name})" not in line:
            problems.append(f"no link to the next notebook {following.name}")
    if last.source.count("\n- ") < 2:
        problems.append("'What to explore next' should suggest a few things")
    return problems


def _params():
    for path in NOTEBOOKS:
        marks = []
        if path.name[:2] in NOT_YET_CONVERTED:
            marks.append(pytest.mark.xfail(strict=True, reason="not yet converted (issue 15)"))
        yield pytest.param(path, id=path.stem, marks=marks)


@pytest.mark.parametrize("path", list(_params()))
def test_notebook_text_follows_the_rules(path):
    nb = nbformat.read(path, as_version=4)
    problems = missing_solutions(nb) + typed_numbers(nb) + missing_navigation(nb, path)
    assert not problems, f"{path.name}:\n" + "\n".join(problems)


def test_the_not_yet_converted_list_names_notebook_numbers():
    assert all(re.fullmatch(r"\d\d", number) for number in NOT_YET_CONVERTED)
    # the numbers of the announced notebooks (09, 10) may be absent until they land
    assert {"03", "04", "05", "06"} & NOT_YET_CONVERTED <= {p.name[:2] for p in NOTEBOOKS}


def test_the_number_rule_catches_typed_results_and_accepts_inputs():
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("TAU = 0.030\nD = 0.20  # m\nprint(err)"),
        nbformat.v4.new_markdown_cell(
            "A 30 ms muscle moves 20 cm; the error is 16 mm and bang-bang is three times "
            "worse. `rest_speed=0.05` and $x = 10 s$ are exempt, as is 2007."
        ),
    ]
    problems = typed_numbers(nb)
    assert len(problems) == 2, problems
    assert "16 mm" in problems[1] and "three times" in problems[0]


def test_the_solution_rule_catches_an_open_or_missing_solution():
    nb = nbformat.v4.new_notebook()
    open_solution = nbformat.v4.new_code_cell("print(1)")
    open_solution.metadata["tags"] = ["solution"]
    nb.cells = [
        nbformat.v4.new_markdown_cell("**Try this.** Do it. *Expected answer:* 1."),
        open_solution,
        nbformat.v4.new_markdown_cell("**Try this.** Again."),
    ]
    problems = missing_solutions(nb)
    assert any("not collapsed" in p for p in problems)
    assert any("without '*Expected answer:*'" in p for p in problems)
    assert any("not followed by a solution" in p for p in problems)
