"""Every reference to a Markdown file in the repository resolves to a file of the repository.

The repository's own text files (code, docs, scripts, configs, help texts: whatever git
tracks, plus new files not yet committed) name documents as bare file names (`teaching.md`),
as paths (`docs/mcap.md`) or as Markdown links (`[x](results.md#late-feedback)`). Rules:

- a bare name resolves if `docs/` or the repository root or the referring file's directory
  holds it;
- a path resolves against the referring file's directory or one of its parents up to the
  root (code builds paths from its crate's directory);
- a Markdown link in a Markdown file resolves from that file's directory, and its `#anchor`
  must be the GitHub anchor of a heading of the target (an anchor alone: of the file itself);
- a section cited by name right after a reference — `docs/envs.md`, "Feedback mappings" — must
  be a heading of the target (or the start of one).

No network, no build: plain text. Outputs that programs write (the report's table) are not
documents of the repository and are listed in GENERATED.
"""

from __future__ import annotations

import pathlib
import re
import subprocess
import unicodedata
from dataclasses import dataclass

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

#: Markdown files that programs write, named in their code and docs; not part of the repository.
GENERATED = {"report/README.md"}

#: A reference: a path or name ending in `.md`, not part of a longer word or URL.
REFERENCE = re.compile(r"(?<![\w./-])((?:\.{1,2}/|/)?(?:[\w.-]+/)*[\w-]+\.md)(?![\w])")
#: A section named right after a reference: `, "Title"` or ` ("Title")`.
SECTION = re.compile(r"""^`?(?:,\s*|\s+\()["“]([^"”\n]+)["”]""")
#: A Markdown link (inline form).
LINK = re.compile(r"\[[^\]\n]*\]\(([^)\s]+)\)")
URL = re.compile(r"[a-z][a-z0-9+.-]*://\S+", re.IGNORECASE)
FENCE = re.compile(r"^\s*(```|~~~)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


def repository_files() -> list[pathlib.Path]:
    try:
        out = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
            cwd=ROOT, capture_output=True, check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.fail("the check lists the repository's files with `git ls-files`: run it in a "
                    "git checkout")
    files = []
    for name in out.decode().split("\0"):
        path = ROOT / name
        if name and path.is_file():
            files.append(path)
    return files


def text_of(path: pathlib.Path) -> str | None:
    data = path.read_bytes()
    if b"\0" in data:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def headings(path: pathlib.Path) -> list[str]:
    """The headings of a Markdown file, outside code fences."""
    found, fenced = [], False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        m = None if fenced else HEADING.match(line)
        if m:
            found.append(m.group(2))
    return found


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text
    text = unicodedata.normalize("NFC", text).lower()
    text = "".join(c for c in text if c.isalnum() or c in " -_")
    return text.replace(" ", "-")


def anchors(path: pathlib.Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for h in headings(path):
        a = anchor(h)
        n = seen.get(a, 0)
        seen[a] = n + 1
        out.add(a if n == 0 else f"{a}-{n}")
    return out


def plain(title: str) -> str:
    return " ".join(title.replace("`", "").replace("*", "").lower().split())


def has_section(path: pathlib.Path, title: str) -> bool:
    want = plain(title)
    for h in map(plain, headings(path)):
        if h == want or (h.startswith(want) and not h[len(want)].isalnum()):
            return True
    return False


def inside(path: pathlib.Path) -> bool:
    try:
        path.resolve().relative_to(ROOT)
    except ValueError:
        return False
    return True


def resolve(reference: str, referrer: pathlib.Path) -> pathlib.Path | None:
    """The file `reference` in `referrer` names, or None."""
    if reference in GENERATED:
        return None
    if "/" not in reference:
        for folder in (ROOT / "docs", ROOT, referrer.parent):
            if (folder / reference).is_file():
                return folder / reference
        return None
    relative = reference.lstrip("/")
    folder = referrer.parent
    while True:
        candidate = folder / relative
        if inside(candidate) and candidate.is_file():
            return candidate.resolve()
        if folder == ROOT:
            return None
        folder = folder.parent


@dataclass
class Problem:
    where: str
    what: str

    def __str__(self) -> str:
        return f"{self.where}: {self.what}"


def link_problems(path: pathlib.Path, line_no: int, line: str) -> list[Problem]:
    where = f"{path.relative_to(ROOT)}:{line_no}"
    out = []
    for target in LINK.findall(line):
        if URL.match(target) or target.startswith("mailto:"):
            continue
        file_part, _, fragment = target.partition("#")
        if file_part and not file_part.endswith(".md"):
            if not (path.parent / file_part).exists():
                out.append(Problem(where, f"link to {target}: no such file"))
            continue
        destination = (path.parent / file_part) if file_part else path
        if not (inside(destination) and destination.is_file()):
            out.append(Problem(where, f"link to {target}: no such file"))
        elif fragment and fragment not in anchors(destination):
            out.append(Problem(where, f"link to {target}: no heading with anchor #{fragment} "
                                      f"in {destination.resolve().relative_to(ROOT)}"))
    return out


def problems() -> list[Problem]:
    found: list[Problem] = []
    for path in repository_files():
        text = text_of(path)
        if text is None:
            continue
        markdown = path.suffix == ".md"
        fenced = False
        for line_no, line in enumerate(text.splitlines(), 1):
            where = f"{path.relative_to(ROOT)}:{line_no}"
            if markdown and FENCE.match(line):
                fenced = not fenced
            if markdown and not fenced:
                found += link_problems(path, line_no, line)
            bare = URL.sub(" ", LINK.sub(lambda m: " " * len(m.group(0)), line))
            for m in REFERENCE.finditer(bare):
                reference = m.group(1)
                if reference in GENERATED:
                    continue
                target = resolve(reference, path)
                if target is None:
                    found.append(Problem(where, f"{reference}: no such file in the repository"))
                    continue
                section = SECTION.match(bare[m.end():])
                if section and not has_section(target, section.group(1)):
                    found.append(Problem(where, f'{reference}, "{section.group(1)}": no such '
                                                f"section in {target.relative_to(ROOT)}"))
    return found


def test_anchor_is_githubs() -> None:
    assert anchor("Scenario 6: KukaReach-v0 from 64×64 images (thesis 5.6)") == \
        "scenario-6-kukareach-v0-from-6464-images-thesis-56"
    assert anchor("The loop (`crates/iil-teach/src/session/`)") == \
        "the-loop-cratesiil-teachsrcsession"
    assert anchor("Scenario 5: direct control — the person") == "scenario-5-direct-control--the-person"


def test_every_markdown_reference_resolves() -> None:
    found = problems()
    assert not found, f"{len(found)} references that do not resolve:\n" + "\n".join(map(str, found))
