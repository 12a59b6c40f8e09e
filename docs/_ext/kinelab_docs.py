"""Pages kinelab's documentation generates from the code while it builds.

- ``_generated/api/``: one page per name in ``kinelab.__all__`` (autodoc + numpydoc), grouped by
  the paper's steps, so a function added to the public API gets its page without editing docs.
- ``_generated/cli.md``: the command-line reference, from the argparse parser ``kinelab.cli``
  builds (usage, description and a table of every option with its default).
- ``_generated/notebooks.md``: the notebook index, from ``notebooks/*.ipynb`` (title and "What
  this notebook shows" of each).
- ``_generated/evaluation_tables.md``: the measured tables, from the README's "Measured" and
  "Accuracy (out of sample)" sections.

Files are rewritten only when their text changes, so incremental builds stay incremental.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import re
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1]
ROOT = DOCS.parent
GENERATED = DOCS / "_generated"

#: The paper's steps and the public names that belong to each; names not listed here are put
#: under "More" by the module they come from, so new public functions still get a page.
GROUPS: list[tuple[str, list[str]]] = [
    (
        "Recordings: reading, writing, the data model",
        [
            "load",
            "save",
            "readers",
            "register_reader",
            "make_positions",
            "validate_positions",
            "to_units",
        ],
    ),
    (
        "Step 1 · joint centres",
        ["joint_centres", "joint_models", "joint_skeleton", "Skeleton", "recognise", "Recognition"],
    ),
    ("Step 2 · speed", ["bridge_gaps", "low_pass", "velocity", "speed"]),
    ("Step 3 · extrema (Osaki et al. 2000)", ["find_extrema"]),
    ("Step 4 · bell-shaped waveforms", ["find_bells"]),
    ("Step 5 · dependency pruning", ["prune", "rules", "register_rule", "rule_parameters"]),
    ("Step 6 · attention segments", ["segment", "Segmentation", "segment_chunked", "run_batch"]),
    (
        "Pictures",
        [
            "plot_speed_bells",
            "plot_timeline",
            "plot_pose",
            "animate",
            "AttentionAnimator",
            "export_animation",
            "AttentionPlayer",
            "LiveAttention",
        ],
    ),
    ("Synthetic data", ["synthetic_dancer", "SyntheticRecording"]),
    ("Settings", ["Settings"]),
    (
        "Errors and warnings",
        [
            "KinelabError",
            "KinelabWarning",
            "FileReadError",
            "UnsupportedFormatError",
            "ValidationError",
            "MissingMarkersError",
            "OutputError",
        ],
    ),
]


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _summary(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.strip().split("\n\n", 1)[0].replace("\n", " ")


def _kind(obj) -> str:
    if inspect.isclass(obj):
        if issubclass(obj, Warning):
            return "autoexception"
        if issubclass(obj, BaseException):
            return "autoexception"
        return "autoclass"
    return "autofunction"


def public_groups(kinelab) -> list[tuple[str, list[str]]]:
    """The public names of ``kinelab`` in the order the API index shows them."""
    names = list(kinelab.__all__)
    groups, seen = [], set()
    for title, members in GROUPS:
        present = [n for n in members if n in names]
        seen.update(present)
        if present:
            groups.append((title, present))
    rest: dict[str, list[str]] = {}
    for name in names:
        if name not in seen:
            module = getattr(getattr(kinelab, name), "__module__", "kinelab") or "kinelab"
            rest.setdefault(module, []).append(name)
    for module, members in sorted(rest.items()):
        groups.append((f"More · `{module}`", members))
    return groups


def write_api(kinelab) -> None:
    """One page per public name, and an index grouped by the paper's steps."""
    api = GENERATED / "api"
    groups = public_groups(kinelab)
    wanted = {f"{n}.rst" for _, members in groups for n in members}
    for old in api.glob("*.rst"):
        if old.name not in wanted:
            old.unlink()
    lines = [
        "# API reference",
        "",
        "Every name in `kinelab.__all__`, one page each, generated from the numpydoc docstrings",
        "(parameters with their units, what comes back, the maths in *Notes*, and *Examples*",
        "that the test suite runs as doctests). Import them from the top level:",
        "`from kinelab import segment, speed, find_extrema`.",
        "",
    ]
    toctree = []
    for title, members in groups:
        lines += [f"## {title}", "", "| name | what it does |", "| --- | --- |"]
        for name in members:
            obj = getattr(kinelab, name)
            directive = _kind(obj)
            options = "   :members:\n" if directive == "autoclass" else ""
            _write(
                api / f"{name}.rst",
                f"{name}\n{'=' * len(name)}\n\n.. currentmodule:: kinelab\n\n"
                f".. {directive}:: {name}\n{options}",
            )
            summary = _summary(obj).replace("|", "\\|")
            lines.append(f"| [`{name}`]({name}.rst) | {summary} |")
            toctree.append(name)
        lines.append("")
    lines += ["```{toctree}", ":hidden:", "", *toctree, "```", ""]
    _write(api / "index.md", "\n".join(lines))


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _options_table(parser: argparse.ArgumentParser) -> list[str]:
    rows = ["| option | default | meaning |", "| --- | --- | --- |"]
    for action in parser._actions:  # argparse's own record of what it accepts
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if action.help == argparse.SUPPRESS:
            continue
        name = ", ".join(action.option_strings) or (action.metavar or action.dest)
        if isinstance(name, tuple):
            name = " ".join(name)
        default = action.default
        shown = (
            ""
            if default in (None, argparse.SUPPRESS, False) or not action.option_strings
            else default
        )
        help_text = (
            (action.help or "") % {"default": default, "prog": parser.prog} if action.help else ""
        )
        shown = f"`{_cell(shown)}`" if shown != "" else ""
        rows.append(f"| `{_cell(name)}` | {shown} | {_cell(help_text)} |")
    return rows


def _find_parser() -> argparse.ArgumentParser:
    cli = importlib.import_module("kinelab.cli")
    build = getattr(cli, "build_parser", None)
    if build is None:  # a package with the entry point in cli/main.py
        build = importlib.import_module("kinelab.cli.main").build_parser
    return build()


def write_cli() -> None:
    """The command-line reference, from the parser the ``kinelab`` command itself uses."""
    parser = _find_parser()
    parser.prog = "kinelab"
    lines = [
        "# Command line",
        "",
        "Generated from the argparse parser of `kinelab.cli` while the site builds, so it always",
        "matches the installed command. Bad input prints one line starting `kinelab: error:` on",
        "stderr and exits with status 2; see [the promises](../promises.md).",
        "",
        "```text",
        parser.format_help().rstrip(),
        "```",
        "",
    ]
    subparsers = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for action in subparsers:
        for name, sub in action.choices.items():
            sub.prog = f"kinelab {name}"
            lines += [f"## `kinelab {name}`", ""]
            lines += ["```text", sub.format_help().rstrip(), "```", ""]
            lines += _options_table(sub) + [""]
    _write(GENERATED / "cli.md", "\n".join(lines))


def notebooks() -> list[Path]:
    """The numbered notebooks, as the site lists them."""
    return sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))


def write_notebook_index() -> None:
    """A page listing every numbered notebook with its title and what it shows."""
    lines = [
        "# Notebooks",
        "",
        "The numbered notebooks walk through the study one step at a time. The pages below are",
        "the notebooks themselves, **executed while this site was built** on the first",
        "14 s of the bundled synthetic sample (`KINELAB_NB_DURATION=14`, as under the tests);",
        "every number and figure on them was computed then. Download the `.ipynb` from the",
        "repository's `notebooks/` folder to run them yourself.",
        "",
        "| notebook | what it shows |",
        "| --- | --- |",
    ]
    entries = []
    for path in notebooks():
        nb = json.loads(path.read_text(encoding="utf-8"))
        first = "".join(nb["cells"][0]["source"])
        title = first.splitlines()[0].lstrip("# ").strip()
        match = re.search(r"\*\*What this notebook shows\.\*\*\s*(.+?)(?:\n\n|$)", first, re.S)
        shows = " ".join(match.group(1).split()) if match else ""
        shows = re.sub(r"\[([^\]]+)\]\([^)]+\)", r"\1", shows)  # links are relative to notebooks/
        # a {doc} role, not a path: the notebooks folder is a link and paths get resolved
        lines.append(f"| {{doc}}`{_cell(title)} </notebooks/{path.stem}>` | {_cell(shows)} |")
        entries.append(f"../notebooks/{path.stem}")
    lines += ["", "```{toctree}", ":hidden:", ":maxdepth: 1", "", *entries, "```", ""]
    _write(GENERATED / "notebooks.md", "\n".join(lines))


def _section(markdown: str, heading: str) -> str:
    match = re.search(rf"^## {re.escape(heading)}.*?$(.*?)(?=^## |\Z)", markdown, re.M | re.S)
    return match.group(1).strip() if match else ""


#: The README sections the evaluation page includes, in order (speed, then accuracy).
EVALUATION_SECTIONS = ["Measured", "Accuracy (out of sample)"]


def write_evaluation_tables() -> None:
    """The measured numbers, from the README (the one place they are kept up to date).

    The first section is included as it is; each further one under a ``###`` heading of its
    own name, its subsections one level lower, so the page's headings stay nested.
    """
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    parts = []
    for k, heading in enumerate(EVALUATION_SECTIONS):
        body = _section(readme, heading)
        if not body:
            raise RuntimeError(f"README.md has no section '## {heading}' for the evaluation page")
        if k:
            body = f"### {heading}\n\n" + re.sub(r"^(#{3,5}) ", r"#\1 ", body, flags=re.M)
        parts.append(body)
    _write(GENERATED / "evaluation_tables.md", "\n\n".join(parts) + "\n")


#: Project pages, in order; those another engineer writes (architecture) appear once they exist.
PROJECT_PAGES = ["promises", "architecture", "evaluation", "changelog"]


def write_project_toc() -> None:
    """The *Project* toctree of the home page, listing the project pages that exist."""
    pages = [p for p in PROJECT_PAGES if (DOCS / f"{p}.md").exists()]
    text = "```{toctree}\n:hidden:\n:maxdepth: 2\n:caption: Project\n\n" + "\n".join(pages)
    _write(GENERATED / "project_toc.md", text + "\n```\n")


def generate(app=None) -> None:
    """Write every generated page (Sphinx ``builder-inited`` hook)."""
    import kinelab

    (GENERATED / "extra").mkdir(parents=True, exist_ok=True)
    write_api(kinelab)
    write_cli()
    write_notebook_index()
    write_evaluation_tables()
    write_project_toc()


def resolve_module_paths(app, env, node, contnode):
    """Resolve ``kinelab.<module>.<name>`` to the public page of ``kinelab.<name>``.

    Docstrings name functions where they are defined (``kinelab.extrema.find_extrema``); the
    site documents each public name once, at the top level. A name that is not public stays
    unresolved, so nitpicky mode still reports it.
    """
    if node.get("refdomain") != "py":
        return None
    import kinelab

    target = node.get("reftarget", "").lstrip("~.")
    parts = target.split(".")
    if target.startswith("kinelab."):
        domain = env.get_domain("py")
        for k in range(1, len(parts)):
            if parts[k] in kinelab.__all__:
                public = ".".join(["kinelab", *parts[k:]])
                found = domain.resolve_any_xref(
                    env, node["refdoc"], app.builder, public, node, contnode
                )
                if found:
                    return found[0][1]
    # A real object that is not public (a helper, a module constant) is shown as code, not
    # linked; a name that exists nowhere (a typo, a stale path) stays a nitpicky warning.
    if _exists(target, node["refdoc"]):
        return contnode
    return None


def _lookup(dotted: str):
    """The object a dotted ``kinelab...`` path names, or None."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        try:
            for attr in parts[k:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def _instance_attribute(dotted: str) -> bool:
    """Tell whether ``pkg.mod.Class.name`` is an attribute instances get (field or self.name)."""
    owner, _, name = dotted.rpartition(".")
    cls = _lookup(owner)
    if not inspect.isclass(cls):
        return False
    fields = set(getattr(cls, "__dataclass_fields__", {})) | set(getattr(cls, "_fields", ()))
    if name in fields:
        return True
    try:
        source = inspect.getsource(cls)
    except (OSError, TypeError):
        return False
    return re.search(rf"\bself\.{re.escape(name)}\s*[:=]", source) is not None


def _exists(target: str, docname: str) -> bool:
    """Tell whether ``target`` names a kinelab object, absolutely or relative to the page."""
    import kinelab

    candidates = [target] if target.startswith("kinelab") else []
    page = docname.rsplit("/", 1)[-1]
    if docname.startswith("_generated/api/") and page in kinelab.__all__:
        obj = getattr(kinelab, page)
        module = getattr(obj, "__module__", "kinelab")
        candidates += [f"{module}.{target}", f"kinelab.{page}.{target}"]
        if inspect.isclass(obj):
            candidates.append(f"{module}.{obj.__name__}.{target}")
    # attributes named from a method's docstring: the page's class, or the target's own class
    candidates = [c for c in candidates if c.startswith("kinelab")]
    return any(_lookup(c) is not None or _instance_attribute(c) for c in candidates)


#: A link from one notebook to another, as Jupyter needs it: ``[text](02_joint_centres.ipynb)``.
NOTEBOOK_LINK = re.compile(r"\[([^\]\\\n]+)\]\((\d\d_\w+)\.ipynb(#[\w-]+)?\)")


def notebook_links(app, docname, source):
    """Rewrite links between notebooks as document references (Sphinx ``source-read``).

    ``docs/notebooks`` links to the repository's ``notebooks/``, so the notebooks run in their
    own folder; MyST resolves path links through that link, outside the source folder, so a
    plain ``02_joint_centres.ipynb`` would not be found. A ``{doc}`` role names the document
    instead. The notebooks themselves keep the links Jupyter follows.
    """
    if not docname.startswith("notebooks/"):
        return

    def doc_role(match: re.Match) -> str:
        target = f"/notebooks/{match.group(2)}"
        return f"{{doc}}`{match.group(1)} <{target}>`"

    source[0] = NOTEBOOK_LINK.sub(doc_role, source[0])


def setup(app):
    """Register the generator with Sphinx."""
    # Sphinx checks ``html_extra_path`` at ``config-inited``, before ``builder-inited`` runs the
    # generator: on a fresh clone the folder must exist by the time the extension is loaded.
    (GENERATED / "extra").mkdir(parents=True, exist_ok=True)
    app.connect("builder-inited", generate)
    app.connect("source-read", notebook_links)
    app.connect("missing-reference", resolve_module_paths)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
