"""The documentation builds with Sphinx with warnings as errors; the how-to code runs; theory covers Eqs. 1–21."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


@pytest.fixture(scope="module")
def html(tmp_path_factory):
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_parser")
    out = tmp_path_factory.mktemp("html")
    r = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q",
                        str(DOCS), str(out)], capture_output=True, text=True, timeout=600, cwd=ROOT)
    return r, out


def test_docs_build_without_warnings(html):
    r, out = html
    assert r.returncode == 0, f"sphinx failed:\n{r.stdout[-4000:]}\n{r.stderr[-8000:]}"
    assert "WARNING" not in r.stderr and "ERROR" not in r.stderr, r.stderr[-8000:]
    for page in ("index", "theory", "howto", "api"):
        assert (out / f"{page}.html").is_file()


def test_every_page_is_in_the_toctree(html):
    r, out = html
    index = (out / "index.html").read_text()
    for md in DOCS.glob("*.md"):
        if md.stem != "index":
            assert f'href="{md.stem}.html"' in index, f"{md.name} is not linked from the index"


def test_theory_links_resolve(html):
    """Every {py:...} role on the theory page names an object the API reference documents."""
    from sphinx.util.inventory import InventoryFile
    r, out = html
    assert r.returncode == 0
    with open(out / "objects.inv", "rb") as fh:
        try:
            inv = InventoryFile.load(fh, "", lambda base, uri: uri)
        except TypeError:                                  # newer Sphinx: loads(content, uri=...)
            fh.seek(0)
            inv = InventoryFile.loads(fh.read(), uri="")
    data = inv.data if hasattr(inv, "data") else inv
    known = set()
    for objs in data.values():
        known.update(objs)
    text = (DOCS / "theory.md").read_text()
    targets = {t.lstrip("~") for t in re.findall(r"\{py:(?:class|func|meth|mod|attr)\}`([^`]+)`", text)}
    assert targets, "the theory page should link to the API"
    missing = sorted(t for t in targets if t not in known)
    assert not missing, f"theory.md links to undocumented objects: {missing}"


def test_theory_maps_every_equation():
    text = (DOCS / "theory.md").read_text()
    rows = re.findall(r"^\|\s*([0-9]+)(?:\s*[–-]\s*([0-9]+))?\s*\|", text, re.M)
    covered = set()
    for a, b in rows:
        covered.update(range(int(a), int(b or a) + 1))
    assert covered >= set(range(1, 22)), f"equations without a row: {sorted(set(range(1, 22)) - covered)}"


def test_howto_code_runs():
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / "howto.md").read_text(), re.S)
    assert len(blocks) >= 5
    # a fresh interpreter: the how-to registers an example scene, which must not leak into other tests
    r = subprocess.run([sys.executable, "-c", "\n\n".join(blocks)], capture_output=True, text=True,
                       timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-4000:]
    assert '"scene": "howto_settling_box"' in r.stdout


# --- the commands the docs quote ------------------------------------------------------------------------

_SUBCOMMANDS = ("run", "sweep", "calibrate", "rheology", "dca", "stress")
_PLACEHOLDER = re.compile(r"^(?:[A-Z][A-Za-z0-9_]*|NAME|KEY=VALUE)$|=[A-Z][A-Za-z0-9_+\-]*$|\.\.\.|…")


def _code_pieces():
    """Per docs page and the README: each line of its fenced blocks (``\\`` continuing a line) and each inline
    code span with its line breaks read as spaces."""
    for page in [*sorted(DOCS.glob("*.md")), ROOT / "README.md"]:
        text = page.read_text()
        fenced = re.findall(r"```[a-z]*\n(.*?)```", text, re.S)
        lines = [ln for block in fenced for ln in block.replace("\\\n", " ").splitlines()]
        spans = re.findall(r"`([^`]*?)`", re.sub(r"```.*?```", "", text, flags=re.S))
        yield page, lines + [" ".join(sp.split()) for sp in spans]


def _quoted_commands():
    """``sphlab <subcommand> ...`` quoted in the docs pages and the README: each line of a fenced block
    (``\\`` continuing it) and each inline code span, split where a span quotes two commands; ``a|b``
    alternatives read as their first; commands with a placeholder (``--set pair_D=D``) left out."""
    out = []
    for page, code in _code_pieces():
        for piece in (p for span in code for p in span.split("sphlab ")[1:]):
            toks = re.split(r"\s(?:python|pytest)\s", f" {piece} ")[0].split()
            if not toks or toks[0] not in _SUBCOMMANDS:
                continue
            cut = []
            for t in toks:
                if t in ("&&", "|", ";", ">", "2>&1") or t.startswith("#"):
                    break
                cut.append(re.sub(r"=([^|\s]+)\|\S+$", r"=\1", t).strip("[]"))
            if not any(_PLACEHOLDER.search(t) for t in cut):
                out.append((page.name, cut))
    return out


def test_every_command_the_docs_quote_still_parses_with_valid_scene_parameters(capsys):
    """A renamed option or scene parameter leaves the docs quoting a command that no longer runs: every full
    command parses, leaves no unknown option, and its ``--set`` (and a sweep's swept) names are parameters of
    its scene with values they accept. Fragments named in prose (``sphlab dca``) are skipped."""
    from sphlab.cli import build_parser
    from sphlab.scenes import get_scene
    cmds = _quoted_commands()
    checked, bad = 0, []
    for page, argv in cmds:
        try:
            args, extra = build_parser().parse_known_args(argv)
        except SystemExit:
            err = capsys.readouterr().err
            if "required" in err or "expected at least one argument" in err:
                continue                                      # a command named in prose, not quoted whole
            bad.append((page, argv, err.strip().splitlines()[-1]))
            continue
        checked += 1
        scene = {"calibrate": "sessile" if getattr(args, "what", "") == "contact-angle" else "droplet",
                 "rheology": "kolmogorov"}.get(args.command, getattr(args, "scene", None))
        try:
            if scene:
                cls = get_scene(scene)
                cls.parse_assignments(getattr(args, "set", None) or [])
                if args.command == "sweep":
                    table = cls.param_table()
                    for opt, val in zip(extra[::2], extra[1::2]):
                        name = opt[2:].replace("-", "_")
                        stem = name[:-1] if name.endswith("s") else None        # as `sphlab sweep` reads it
                        name = next((c for c in (name, stem, getattr(cls, "sweep_aliases", {}).get(name))
                                     if c and c in table), None)
                        if name is None:
                            raise ValueError(f"{opt} is no parameter of {scene}")
                        for v in val.split(","):
                            table[name].parse(v)
                elif extra:
                    raise ValueError(f"unknown options {extra}")
        except Exception as exc:                              # noqa: BLE001 - reported with its command
            bad.append((page, argv, f"{type(exc).__name__}: {exc}"))
    assert checked >= 60, f"only {checked} full commands found in the docs (79 when written)"
    assert not bad, "\n".join(f"{p}: sphlab {' '.join(a)}\n    {e}" for p, a, e in bad)


def _quoted_benchmarks():
    """``python benchmarks/NAME.py ...`` quoted in the docs and the README (placeholders and shell variables
    left out, a command cut at the first shell operator)."""
    out = []
    for page, code in _code_pieces():
        for m in (m for span in code for m in re.finditer(r"python (benchmarks/[a-z0-9_]+\.py)(.*?)(?=python |$)",
                                                          span)):
            cut = []
            for t in m.group(2).split():
                if t in ("&&", "|", ";", ">", "2>&1", "(the", "then", "done") or t.startswith(("#", "(")):
                    break
                cut.append(t.rstrip(";").strip("[]"))
            if not any(_PLACEHOLDER.search(t) or "$" in t for t in cut):
                out.append((page.name, m.group(1), cut))
    return out


def test_every_benchmark_command_the_docs_quote_still_parses(monkeypatch):
    """Each quoted ``python benchmarks/...`` command is accepted by its script's argument parser (the script
    is stopped right after parsing): a renamed or removed option fails here, not in a reader's shell."""
    import argparse
    import importlib.util

    class Parsed(Exception):
        pass
    real = argparse.ArgumentParser.parse_args

    def parse_then_stop(self, args=None, namespace=None):
        real(self, args, namespace)
        raise Parsed
    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse_then_stop)
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    cmds = _quoted_benchmarks()
    bad = []
    for page, script, argv in cmds:
        spec = importlib.util.spec_from_file_location(Path(script).stem, ROOT / script)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        try:
            mod.main(argv)
            bad.append((page, script, argv, "ran without parsing its arguments"))
        except Parsed:
            pass
        except SystemExit as exc:
            bad.append((page, script, argv, f"exit {exc.code}"))
    assert len(cmds) >= 30, f"only {len(cmds)} benchmark commands found (48 when written)"
    assert not bad, "\n".join(f"{p}: python {s} {' '.join(a)}: {e}" for p, s, a, e in bad)
