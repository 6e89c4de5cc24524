"""Every command the README and docs/ show is run, and exits as the text says.

What is run:
  * each line starting with `elbow` (or `$ elbow`) inside a fenced ```sh / ```bash /
    ```shell / ```console block of README.md and docs/*.md, through bash with `set -o
    pipefail`, with target/release/elbow first on PATH, in a scratch folder holding copies of
    the repository's scenarios/ and examples/ (the blocks of one document share the folder and
    run in order, so a later command may read an earlier one's output);
  * each ```python block, under this Python (with the package `elbow` that test.sh
    installs), in the same kind of scratch folder, after the document's earlier Python
    blocks (which it may build on, as a reader's session would).

Markers (an HTML comment on the line before a block, invisible when rendered):

    <!-- commands: exit 2 -->            every `elbow` line of the block must exit with 2
    <!-- commands: skip REASON -->       the block is not run (a server, a cluster, a long run);
                                         the test reports it as skipped, with its reason

Without a marker a command must exit 0. Every relative link in these documents must also
point at a file that exists.
"""
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SHELL = {"sh", "bash", "shell", "console"}
MARKER = re.compile(r"<!--\s*commands:\s*(skip|exit)\s*(.*?)\s*-->")
TIMEOUT_S = 300


def fenced_blocks(doc):
    """(line number of the opening fence, info string, body lines, marker or None)."""
    lines = doc.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        line = lines[i].strip()
        if not line.startswith("```"):
            i += 1
            continue
        info = line[3:].strip().lower()
        j = i + 1
        while j < len(lines) and not lines[j].strip().startswith("```"):
            j += 1
        k = i - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        marker = MARKER.search(lines[k]) if k >= 0 else None
        out.append((i + 1, info, lines[i + 1:j], marker.groups() if marker else None))
        i = j + 1
    return out


def shell_commands(body):
    """The `elbow` command lines of a shell block (trailing `\\` joins lines)."""
    joined, cur = [], ""
    for line in body:
        cur += line.strip() if cur else line.rstrip()
        if cur.endswith("\\"):
            cur = cur[:-1].rstrip() + " "
            continue
        joined.append(cur.strip())
        cur = ""
    cmds = [re.sub(r"^\$\s+", "", c) for c in joined]
    return [c for c in cmds if re.match(r"elbow(\s|$)", c)]


def cases():
    """One pytest case per shell command or python block, skipped ones marked."""
    out = []
    for doc in DOCS:
        rel = doc.relative_to(ROOT).as_posix()
        python_so_far = []  # a document's Python blocks build on each other (imports, names)
        for line, info, body, marker in fenced_blocks(doc):
            if info in SHELL:
                items = [("sh", c) for c in shell_commands(body)]
            elif info == "python":
                items = [("python", "\n".join(python_so_far + body))]
                if not (marker and marker[0] == "skip"):
                    python_so_far += body
            else:
                continue
            for kind, text in items:
                want, marks = 0, []
                if marker and marker[0] == "skip":
                    assert marker[1], f"{rel}:{line}: a skip marker needs a reason"
                    marks = [pytest.mark.skip(reason=f"{rel}:{line}: {marker[1]}")]
                elif marker:
                    want = int(marker[1])
                first = (body[0] if kind == "python" and body else text).strip()
                out.append(pytest.param(rel, line, kind, text, want, marks=marks,
                                        id=f"{rel}:{line}:{first[:40]}"))
    return out


CASES = cases()
_scratch = {}


def scratch_for(rel, tmp_path_factory):
    """One folder per document, with copies of scenarios/ and examples/."""
    if rel not in _scratch:
        d = tmp_path_factory.mktemp(re.sub(r"\W", "_", rel))
        for sub in ("scenarios", "examples"):
            if (ROOT / sub).is_dir():
                shutil.copytree(ROOT / sub, d / sub)
        _scratch[rel] = d
    return _scratch[rel]


@pytest.mark.parametrize("rel,line,kind,text,want", CASES)
def test_documented_command_runs(rel, line, kind, text, want, elbow_bin, tmp_path_factory):
    cwd = scratch_for(rel, tmp_path_factory)
    env = dict(os.environ)
    env["PATH"] = f"{elbow_bin.parent}{os.pathsep}{env.get('PATH', '')}"
    if kind == "sh":
        argv = ["bash", "-o", "pipefail", "-c", text]
    else:
        argv = [sys.executable, "-c", text]
        env["MPLBACKEND"] = "Agg"
    p = subprocess.run(argv, cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                       capture_output=True, text=True, timeout=TIMEOUT_S)
    assert p.returncode == want, (
        f"{rel} line {line}: `{text}` exited {p.returncode}, the document says {want}\n"
        f"{p.stderr.strip()[-2000:]}")


def test_the_documents_show_commands_and_count_their_skips():
    ran = [c for c in CASES if not c.marks]
    skipped = [c for c in CASES if c.marks]
    shells = [c for c in ran if c.values[2] == "sh"]
    assert len(shells) >= 15, f"only {len(shells)} shell commands found in README.md and docs/"
    assert len(skipped) <= len(ran) // 3, (
        f"{len(skipped)} skipped against {len(ran)} run: "
        + "; ".join(c.marks[0].kwargs["reason"] for c in skipped))
    print(f"{len(ran)} documented commands run, {len(skipped)} skipped")


def test_the_markers_are_read():
    body = ["elbow fk 0 0 \\", "  --json", "$ elbow ik 5 0", "cargo build", "# elbow"]
    assert shell_commands(body) == ["elbow fk 0 0 --json", "elbow ik 5 0"]
    assert MARKER.search("<!-- commands: exit 2 -->").groups() == ("exit", "2")
    assert MARKER.search("<!-- commands: skip needs a server -->").groups() == ("skip", "needs a server")


@pytest.mark.parametrize("doc", DOCS + sorted(ROOT.glob("crates/*/README.md")),
                         ids=lambda d: d.relative_to(ROOT).as_posix())
def test_relative_links_resolve(doc):
    missing = []
    for link in re.findall(r"\]\(([^)\s]+)\)", doc.read_text()):
        if re.match(r"[a-z][a-z0-9+.-]*:", link) or link.startswith("#"):
            continue
        path = link.partition("#")[0]
        if not (doc.parent / path).exists():
            missing.append(link)
    assert not missing, f"{doc.relative_to(ROOT)}: links to missing files: {missing}"
