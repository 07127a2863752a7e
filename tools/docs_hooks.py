"""MkDocs hooks of the clce-fem documentation (``hooks:`` in mkdocs.yml).

* **Demos as pages.** Every ``demos/<name>.py`` is a literate script: its comment blocks
  between blank lines (and those that open with a heading, ``# ## ...``) are Markdown, the
  rest is code. :func:`literate` turns it into the page ``demos/<name>.md`` at
  build time (code in fenced ``python`` blocks); the scripts are not changed.
* **Files outside docs/.** The Markdown sources link to the repository's other files by their
  paths relative to the source (``../validation/REPORT.md``), so that they read right in a
  checkout and on a forge. Every such target (and, recursively, what a Markdown target links
  to: the reports' figures) is added to the site under its path in the repository (a page if it
  is Markdown, a copied file otherwise), and the link is rewritten to it, so ``mkdocs build
  --strict`` sees no link leaving the documentation.
* **docs/fields.md** is written separately; while it does not exist a placeholder page stands
  in for it, so that the navigation builds.
* **Docstring roles.** The API pages render the package's docstrings, which use Sphinx roles
  (``:func:`inflate```, ``:data:`~clce_fem.model.presets.ALPHA```); they are shown as code
  (``inflate``, ``ALPHA``).

:func:`relative_links` is also what ``tests/test_docs.py`` uses to check that every relative
link of README.md and docs/*.md points to an existing file; this module imports MkDocs only
inside the hooks, so that test runs without it.
"""

from __future__ import annotations

import logging
import posixpath
import re
from pathlib import Path
from urllib.parse import unquote

log = logging.getLogger("mkdocs.hooks.clce_fem")

#: An inline link or image target: ``](target)``, ``](<target>)``, ``](target "title")``.
_INLINE = re.compile(r"\]\(\s*(<[^>\n]*>|[^)\s]+)(?:\s+(?:\"[^\"\n]*\"|'[^'\n]*'))?\s*\)")
#: A reference definition: ``[label]: target``.
_REFERENCE = re.compile(r"^[ ]{0,3}\[[^\]\n]+\]:[ \t]*(<[^>\n]*>|\S+)", re.M)
_FENCE = re.compile(r"^[ \t]*(`{3,}|~{3,})")
_CODE_SPAN = re.compile(r"(?<!`)(`+)(?!`)(.+?)(?<!`)\1(?!`)", re.S)
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
#: A Sphinx role in a docstring (``:func:`name```), as rendered: before ``<code>name</code>``,
#: or with its backticks inside a code span (a parameter's default value).
_ROLE = r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj|const):"
_ROLES = (
    (re.compile(_ROLE + r"<code>~(?:[\w.]+\.)?(\w+)</code>"), r"<code>\1</code>"),
    (re.compile(_ROLE + r"(?=<code)"), ""),
    (re.compile(_ROLE + r"`~(?:[\w.]+\.)?(\w+)`"), r"\1"),
    (re.compile(_ROLE + r"`([^`<]+)`"), r"\1"),
)

#: Pages written separately that may not exist yet, with the text that stands in for them.
PLACEHOLDERS: dict[str, str] = {}
PLACEHOLDERS["fields.md"] = """# Fields and file formats

This page, the description of the fields in `fields.xdmf` and of the file formats, is being
written. Until it is here, the tables of a run are described in
[Outputs of a run](outputs.md).
"""


# --- links ---------------------------------------------------------------------------------
def _mask_code(text: str) -> str:
    """``text`` with fenced code blocks and code spans blanked out (same length and lines)."""
    out: list[str] = []
    fence: str | None = None
    for line in text.splitlines(keepends=True):
        m = _FENCE.match(line)
        if fence is None and m:
            fence = m.group(1)[0] * len(m.group(1))
            out.append(_blank(line))
        elif fence is not None:
            if m and m.group(1).startswith(fence) and not line.strip().strip(fence[0]):
                fence = None
            out.append(_blank(line))
        else:
            out.append(line)
    masked = "".join(out)
    return _CODE_SPAN.sub(lambda m: _blank(m.group(0)), masked)


def _blank(s: str) -> str:
    return re.sub(r"[^\n]", " ", s)


def relative_links(text: str) -> list[tuple[int, int, str]]:
    """The relative link targets of the Markdown ``text`` outside code, as ``(start, end,
    target)`` spans of ``text`` (``target`` without angle brackets, with any ``#fragment``).
    Links with a scheme (``https:``, ``mailto:``), absolute paths and in-page anchors are left
    out."""
    masked = _mask_code(text)
    found = []
    for pattern in (_INLINE, _REFERENCE):
        for m in pattern.finditer(masked):
            start, end = m.span(1)
            target = text[start:end]
            if target.startswith("<") and target.endswith(">"):
                start, end, target = start + 1, end - 1, target[1:-1]
            if not target or target.startswith(("#", "/")) or _SCHEME.match(target):
                continue
            found.append((start, end, target))
    return sorted(found)


def link_path(target: str) -> str:
    """The file part of a link target (no ``#fragment`` or ``?query``, percent-decoded)."""
    return unquote(re.split(r"[#?]", target, maxsplit=1)[0])


# --- literate demos ------------------------------------------------------------------------
def _is_comment(line: str) -> bool:
    text = line.lstrip(" ")
    return text == "#" or (text.startswith("# ") and not text.startswith("#!"))


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip(" "))


def literate(source: str, name: str | None = None) -> str:
    """The Markdown page of a literate script.

    A block of comment lines after a blank line (or the start of the file) becomes Markdown
    if it opens with a heading (``# ## ...``, also indented, inside a function), or if it
    starts at the beginning of its lines and a blank line (or the end of the file) follows it.
    Everything else is fenced ``python`` code, the comments attached to code included.
    ``name``: the script's path, named in a note under the page's first heading.
    """
    lines = source.splitlines()
    blocks: list[str] = []
    code: list[str] = []

    def flush() -> None:
        while code and not code[0].strip():
            code.pop(0)
        while code and not code[-1].strip():
            code.pop()
        if code:
            blocks.append("```python\n" + "\n".join(code) + "\n```")
        code.clear()

    i = 0
    while i < len(lines):
        if not _is_comment(lines[i]):
            code.append(lines[i])
            i += 1
            continue
        j, indent = i, _indent(lines[i])
        while j < len(lines) and _is_comment(lines[j]) and _indent(lines[j]) == indent:
            j += 1
        after_blank = i == 0 or not lines[i - 1].strip()
        before_blank = j == len(lines) or not lines[j].strip()
        heading = lines[i].lstrip(" ").startswith("# #")
        if after_blank and (heading or (before_blank and indent == 0)):
            flush()
            blocks.append("\n".join(line.lstrip(" ")[2:] for line in lines[i:j]))
        else:  # a comment attached to code stays in the code
            code.extend(lines[i:j])
        i = j
    flush()
    if name and blocks and blocks[0].startswith("# "):
        title, _, rest = blocks[0].partition("\n")
        note = (f"*This page is the script `{name}`: the text is its comments, the code is "
                f"the rest. Run it with `python {name} --help`.*")
        blocks[0] = f"{title}\n\n{note}\n{rest}"
    return "\n\n".join(blocks) + "\n"


# --- the hooks -----------------------------------------------------------------------------
_STATE: dict = {}


def _register(real: Path, uri: str, source: Path | None = None) -> None:
    _STATE["uri"][real] = uri
    if source is not None:
        _STATE["source"][uri] = source


def _free_uri(rel: str, files) -> str:
    """A site path for the repository file ``rel`` that no documentation file has: its own,
    or under ``repository/`` if that is taken (MkDocs makes a README the index of its folder,
    so a README also takes the folder's index)."""
    taken = {rel}
    if Path(rel).stem.lower() in ("readme", "index"):
        folder = posixpath.dirname(rel)
        taken |= {posixpath.join(folder, name) for name in ("index.md", "README.md")}
    if all(files.get_file_from_path(uri) is None for uri in taken):
        return rel
    return f"repository/{rel}"


def on_files(files, config):
    """Add the demos' pages, the placeholder of docs/fields.md and every file outside docs/
    that a page links to."""
    from mkdocs.structure.files import File, InclusionLevel

    repo = Path(config.config_file_path).resolve().parent
    docs = Path(config.docs_dir).resolve()
    _STATE.clear()
    _STATE.update(repo=repo, docs=docs, uri={}, source={})
    queue: list[tuple[str, Path, str]] = []  # (site path, source file, Markdown)
    for f in files:
        if f.abs_src_path is not None:
            real = Path(f.abs_src_path).resolve()
            _register(real, f.src_uri, real if f.is_documentation_page() else None)
            if f.is_documentation_page():
                queue.append((f.src_uri, real, real.read_text(encoding="utf-8")))
    for uri, text in PLACEHOLDERS.items():
        if files.get_file_from_path(uri) is None:
            log.info(f"docs/{uri} does not exist yet: a placeholder page stands in for it")
            files.append(File.generated(config, uri, content=text))
    for script in sorted((repo / "demos").glob("*.py")):
        if script.name.startswith("_"):
            continue
        uri = f"demos/{script.stem}.md"
        if files.get_file_from_path(uri) is not None:
            continue  # a hand-written page of the same name wins
        page = literate(script.read_text(encoding="utf-8"), f"demos/{script.name}")
        files.append(File.generated(config, uri, content=page))
        _register(script.resolve(), uri, script.resolve())
        queue.append((uri, script.resolve(), page))
    while queue:
        _uri, source, text = queue.pop()
        for _start, _end, target in relative_links(text):
            real = (source.parent / link_path(target)).resolve()
            if real in _STATE["uri"] or not real.is_file() or not real.is_relative_to(repo):
                continue  # known, or a broken link: MkDocs reports those
            if real.is_relative_to(docs):
                continue  # a documentation file MkDocs excluded: leave it to MkDocs
            rel = real.relative_to(repo).as_posix()
            uri = _free_uri(rel, files)
            files.append(File.generated(config, uri, abs_src_path=str(real),
                                        inclusion=InclusionLevel.NOT_IN_NAV))
            markdown = real.suffix.lower() == ".md"
            _register(real, uri, real if markdown else None)
            if markdown:
                queue.append((uri, real, real.read_text(encoding="utf-8")))
    return files


def on_page_markdown(markdown, page, config, files):
    """Rewrite the page's links to files outside docs/ to their copies in the site."""
    source = _STATE.get("source", {}).get(page.file.src_uri)
    if source is None:
        return markdown
    here = posixpath.dirname(page.file.src_uri)
    out, last = [], 0
    for start, end, target in relative_links(markdown):
        path = link_path(target)
        if not path:
            continue
        uri = _STATE["uri"].get((source.parent / path).resolve())
        if uri is None:
            continue
        new = posixpath.relpath(uri, here or ".") + target[len(re.split(r"[#?]", target)[0]):]
        if new != target:
            out += [markdown[last:start], new]
            last = end
    return "".join(out) + markdown[last:]


def strip_roles(html: str) -> str:
    """``html`` without the Sphinx roles of the docstrings: ``:func:`name``` is shown as the
    code ``name``, and ``:data:`~a.b.c``` (the short form) as ``c``."""
    for pattern, replacement in _ROLES:
        html = pattern.sub(replacement, html)
    return html


def on_page_content(html, page, config, files):
    """Show the docstrings' Sphinx roles as plain code."""
    return strip_roles(html)
