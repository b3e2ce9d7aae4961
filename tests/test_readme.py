"""The README cannot drift: its Quickstart is what CI runs, the commands it names exist, its
links and pictures are there.

- The Quickstart block (between ``<!-- quickstart -->`` and ``<!-- /quickstart -->``) holds two
  command lines; the second, the tests, is character for character the one ``.ci/run`` runs, and
  ``.ci/run`` calls ``.ci/quickstart``, which runs both lines from those same markers in a fresh
  clone.
- Every ``engine SUBCOMMAND`` and ``generator SUBCOMMAND`` written in code in README.md,
  examples/README.md and docs/*.md is one the installed commands list in their ``--help``, and
  every ``--option`` on a line of a README code block that starts with ``engine SUBCOMMAND`` is
  in that subcommand's ``--help``.
- Every relative link and picture in those files points to a file that exists (and to a heading
  of it, for ``#anchors``); pictures README.md shows are PNGs under 300 kB.
"""

from __future__ import annotations

import keyword
import re
import shutil
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted([README, ROOT / "examples" / "README.md", *(ROOT / "docs").glob("*.md")])
START, END = "<!-- quickstart -->", "<!-- /quickstart -->"
#: Subcommands the docs name that are not the project's own: docs/PLUGINS.md's example plugin.
HYPOTHETICAL = {"generator": {"star"}}
MAX_PICTURE_BYTES = 300_000


def quickstart_lines(text: str) -> list[str]:
    """The command lines of the Quickstart block: not blank, not comments, not fences (the same
    rule as .ci/quickstart's)."""
    assert text.count(START) == 1 and text.count(END) == 1, "README needs one Quickstart block"
    block = text.split(START, 1)[1].split(END, 1)[0]
    return [line for line in block.splitlines()
            if line.strip() and not line.startswith(("```", "#"))]


def test_quickstart_block_is_two_command_lines():
    lines = quickstart_lines(README.read_text(encoding="utf-8"))
    assert len(lines) == 2, lines
    main, tests = lines
    assert main.startswith("python3 -m venv .venv && .venv/bin/pip install -e . && ")
    assert "generator solarSystem" in main and "-o demo.png" in main
    assert tests == ("python3 -m venv .venv && .venv/bin/pip install -e '.[test]' && "
                     ".venv/bin/python -m pytest")


def test_ci_runs_the_readme_test_command_and_the_quickstart():
    tests = quickstart_lines(README.read_text(encoding="utf-8"))[1]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert tests in ci, ".ci/run must run the README's test command exactly as written"
    after = ci[ci.index(tests) + 1:]
    assert any(line.strip().startswith("bash .ci/quickstart") for line in after)
    quickstart = (ROOT / ".ci" / "quickstart").read_text(encoding="utf-8")
    assert START in quickstart and END.replace("/", "\\/") in quickstart
    assert "git clone" in quickstart and "demo.png" in quickstart


# ------------------------------------------------------------------ commands


def _script(name: str) -> str:
    here = Path(sys.executable).parent / name
    found = str(here) if here.exists() else shutil.which(name)
    if found is None:
        pytest.fail(f"the '{name}' command is not installed (pip install -e .)")
    return found


@lru_cache(maxsize=None)
def help_text(*words: str) -> str:
    done = subprocess.run([_script(words[0]), *words[1:], "--help"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, (words, done.stderr)
    return done.stdout


def engine_subcommands() -> set[str]:
    text = help_text("engine")
    section = text.split("COMMAND\n", 2)[-1].split("\noptions:", 1)[0]
    names = set(re.findall(r"^    ([a-z]\w*)\s", section, re.M))
    assert {"info", "validate", "render", "run", "bench", "backends"} <= names, text
    return names


def generator_subcommands() -> set[str]:
    text = help_text("generator")
    names = set(re.findall(r"^  generator (\w+)", text, re.M))       # the primitives
    commands = text.split("\ncommands:\n", 1)[1].split("\n\n", 1)[0]
    names |= set(re.findall(r"^  (\w+)\s", commands, re.M))          # solarSystem, list, bench
    assert {"sphere", "ring", "solarSystem", "list", "bench"} <= names, text
    return names


def fenced_blocks(text: str) -> list[tuple[str, str]]:
    """(info string, body) of each fenced code block of a Markdown text."""
    blocks, info, body = [], None, []
    for line in text.splitlines():
        if line.startswith("```"):
            if info is None:
                info, body = line[3:].strip(), []
            else:
                blocks.append((info, "\n".join(body)))
                info = None
        elif info is not None:
            body.append(line)
    return blocks


def prose(text: str) -> str:
    """The text outside fenced code blocks."""
    out, inside = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            inside = not inside
        elif not inside:
            out.append(line)
    return "\n".join(out)


def code_spans(text: str) -> list[str]:
    """Fenced code blocks and inline code of a Markdown text."""
    return ([body for _, body in fenced_blocks(text)]
            + re.findall(r"`([^`\n]+)`", prose(text)))


def mentioned(program: str, text: str) -> set[str]:
    found = set()
    for span in code_spans(text):
        found |= set(re.findall(rf"(?:^|[\s/(`$]){program} +([a-z][A-Za-z]*)\b", span, re.M))
    return {word for word in found if not keyword.iskeyword(word)}   # from generator import


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_subcommand_the_docs_name_exists(doc):
    text = doc.read_text(encoding="utf-8")
    for program, known in (("engine", engine_subcommands), ("generator", generator_subcommands)):
        missing = mentioned(program, text) - known() - HYPOTHETICAL.get(program, set())
        assert not missing, f"{doc.name} names {program} subcommands that do not exist: {missing}"


def test_readme_engine_options_exist():
    text = README.read_text(encoding="utf-8")
    lines = [line.split("#", 1)[0] for info, body in fenced_blocks(text) if not info
             for line in body.splitlines()]
    current = None
    checked = 0
    for line in lines:
        words = line.split()
        if words[:1] == ["engine"] and len(words) > 1:
            current = words[1]
        elif not line.startswith(" "):      # continuation lines are indented
            current = None
        if current is None:
            continue
        help_words = set(re.findall(r"--[\w-]+", help_text("engine", current)))
        for option in re.findall(r"(?<![\w-])--[\w-]+", line):
            assert option in help_words, f"engine {current} has no {option}"
            checked += 1
    assert checked >= 15


def test_readme_generator_options_exist():
    text = README.read_text(encoding="utf-8")
    section = text.split("\n## The generator\n", 1)[1].split("\n## ", 1)[0]
    options = {option for span in code_spans(section)
               for option in re.findall(r"(?<![\w-])--[\w-]+", span)}
    known = set(re.findall(r"--[\w-]+", help_text("generator")))
    known |= set(re.findall(r"--[\w-]+", help_text("generator", "solarSystem")))
    known |= set(re.findall(r"--[\w-]+", help_text("generator", "bench")))
    assert {"--digits", "--force", "--seed", "--asteroids", "--quick"} <= options
    assert options <= known, options - known


# ------------------------------------------------------------------ links


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    text = prose(path.read_text(encoding="utf-8"))
    return {slug(h) for h in re.findall(r"^#{1,6} +(.+?)\s*$", text, re.M)}


def links(text: str) -> list[str]:
    text = re.sub(r"`[^`\n]*`", "", prose(text))
    return re.findall(r"!?\[[^\]]*\]\(\s*([^)\s]+)[^)]*\)", text)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_point_to_existing_files(doc):
    text = doc.read_text(encoding="utf-8")
    bad = []
    for target in links(text):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):       # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        path = (doc.parent / file).resolve() if file else doc
        if not path.exists():
            bad.append(f"{target}: no such file")
        elif anchor and path.suffix == ".md" and anchor not in anchors(path):
            bad.append(f"{target}: no heading #{anchor}")
    assert not bad, f"{doc.name}: {bad}"


def test_readme_pictures_are_small_pngs():
    pictures = [t for t in re.findall(r"!\[[^\]]*\]\(([^)\s]+)", README.read_text("utf-8"))]
    assert len(pictures) >= 5
    for target in pictures:
        path = ROOT / target
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", target
        assert len(data) < MAX_PICTURE_BYTES, f"{target}: {len(data)} bytes"
