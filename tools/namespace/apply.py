#!/usr/bin/env python3
"""Move screwdoe's packages under one import namespace, ``screwdoe.*`` (issue 19, part 4).

Usage, from anywhere::

    python apply.py /path/to/checkout [--dry-run] [--no-ruff]

The repository keeps its top-level folders (_validation/, geometry/, solver/, doe/,
surrogate/, studies/); they install as ``screwdoe._validation``, ``screwdoe.geometry``, ...
through setuptools' package-dir mapping, and ``screwdoe`` itself is a PEP 420 namespace
package (no ``__init__.py`` anywhere; see README.md beside this script for why).

What it changes (every step is a rule, so files added after this script was written are
handled as well; running it twice changes nothing the second time):

1. pyproject.toml: an explicit package list (every package folder found on disk, prefixed),
   the package-dir mapping, package-data keys, module paths in string values (the console
   script), and ruff's ``known-first-party = ["screwdoe"]``.
2. Every ``*.py`` file (git's tracked and untracked-but-not-ignored files):
   - import statements of the six packages (``from solver._step import x``,
     ``import solver.materials as m``, ``import doe`` -> ``from screwdoe import doe``);
   - module paths in string literals (``"studies._evaluate.simulate_point"``,
     ``f"studies.commands.{name}"``, ``"solver."``, ``"studies.cli:main"``,
     ``importlib.import_module("solver")``, import lines inside code strings);
   - references in docstrings, comments and messages (``solver.simulate_conveyor``), but only
     where the first name after the package is one of its modules or of the names its
     ``__init__`` binds (so "geometry.clearance", a spec field, and "geometry.json", a file,
     stay) and only where the line stays within ruff's line length. Words ("the solver"),
     variables, keyword arguments and dict keys are never touched.
   - the source digests (``*.py`` bytes hashed into every point key and the analysis key) read
     each file with the namespace prefix taken out (`namespace_neutral`), so that the rename
     alone does not change them.
3. Every ``*.md`` file: the same references, ``python -m studies.cli`` lines and import lines
   in code blocks; a fenced block that checks out another commit (``git worktree add``,
   ``git checkout``) is left alone, since it runs that commit's code and names.
4. A few semantic edits, each anchored on the text it replaces (reported when the anchor is
   gone): the installation check's package names and its tests, surrogate's AttributeError
   message, the README's layout note and Python API section, and a new test
   (tests/test_namespace.py) that keeps pyproject's package list equal to the folders.
5. ``ruff check --select I --fix`` and ``ruff format`` on the changed Python files (import
   blocks re-sorted, long import lines wrapped).

TOML study specs and material catalogues are not edited: a spec's text is hashed into its
study's identity (resuming a stored study compares it), and the comments there are prose.
"""

from __future__ import annotations

import argparse
import ast
import io
import re
import shutil
import subprocess
import sys
import tokenize
from dataclasses import dataclass, field
from pathlib import Path

NS = "screwdoe"
PACKAGES = ("_validation", "geometry", "solver", "doe", "surrogate", "studies")
_P = "|".join(PACKAGES)
#: a reference to one of the packages: not preceded by a word character, a dot (attribute of
#: something else, or already ``screwdoe.``), a slash (a path) or a hyphen
_REF = re.compile(rf"(?<![\w./\\-])({_P})((?:\.[A-Za-z_]\w*)*)(\.?)")
#: a line of code in text: indentation (or a doctest prompt), then statements
_CODE_LINE = re.compile(r"^(?P<indent>[ \t]*(?:>>> |\.\.\. )?)(?P<code>(?:from|import)[ \t].*)$")
#: an import statement of one of the packages (absolute)
_IMPORT_STMT = re.compile(rf"^(?:from\s+(?:{_P})(?:\.[\w.]+)?\s+import\b|import\s+(?:{_P})\b)")
_EXCLUDED_DIRS = {".git", "build", "dist", "__pycache__", "results", ".hypothesis", "node_modules"}
_OTHER_COMMIT = re.compile(r"git (worktree add|checkout|switch)\b")


# --------------------------------------------------------------------------------------------
# What the packages hold


@dataclass
class Index:
    """The modules of the six packages and the names their ``__init__`` files bind."""

    modules: set[str] = field(default_factory=set)  # "solver", "solver._step", "solver.bulk_tests"
    exports: dict[str, set[str]] = field(default_factory=dict)  # "solver" -> {"Simulation", ...}
    subpackages: list[str] = field(default_factory=list)  # "solver", "solver.bulk_tests", ...

    def resolves(self, package: str, chain: list[str]) -> bool:
        """Whether ``package.chain[0]...`` names a module of the package or something its
        ``__init__`` binds (dunder names excluded: ``solver.__file__`` is an attribute)."""
        if not chain:
            return False
        first = chain[0]
        if first.startswith("__"):
            return False
        return f"{package}.{first}" in self.modules or first in self.exports.get(package, set())


def build_index(root: Path) -> Index:
    index = Index()
    for package in PACKAGES:
        base = root / package
        if not (base / "__init__.py").is_file():
            raise SystemExit(f"{root}: no package folder {package}/ (is this a screwdoe checkout?)")
        for path in sorted(base.rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
                index.subpackages.append(".".join(parts))
            index.modules.add(".".join(parts))
        index.exports[package] = _bound_names(base / "__init__.py")
    index.subpackages.sort(key=lambda s: (PACKAGES.index(s.split(".")[0]), s))
    return index


def _bound_names(init: Path) -> set[str]:
    """Top-level names of an ``__init__.py``: imports, defs, classes, assignments, ``__all__``
    entries and the keys of a lazy-export table (a dict of name -> ``".module"``)."""
    names: set[str] = set()
    tree = ast.parse(init.read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                names.add((alias.asname or alias.name).split(".")[0])
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                if isinstance(target, ast.Name):
                    names.add(target.id)
            value = node.value
            if isinstance(value, (ast.List, ast.Tuple)):
                names.update(
                    e.value
                    for e in value.elts
                    if isinstance(e, ast.Constant) and isinstance(e.value, str)
                )
            if isinstance(value, ast.Dict) and all(
                isinstance(v, ast.Constant) and isinstance(v.value, str) and v.value.startswith(".")
                for v in value.values
            ):
                names.update(k.value for k in value.keys if isinstance(k, ast.Constant))
    return {n for n in names if not n.startswith("__")}


# --------------------------------------------------------------------------------------------
# Text rules shared by strings, comments and Markdown


def rewrite_refs(text: str, index: Index) -> str:
    """Prefix every resolvable package reference in `text` (see `Index.resolves`)."""

    def sub(m: re.Match) -> str:
        package, chain = m.group(1), [c for c in m.group(2).split(".") if c]
        if not index.resolves(package, chain):
            return m.group(0)
        return f"{NS}.{m.group(0)}"

    return _REF.sub(sub, text)


def rewrite_import_statement(stmt: str) -> str:
    """One import statement as text (``from solver import x``, ``import doe``, ...)."""
    m = re.match(rf"from(\s+)({_P})(\b[\w.]*)(\s+import\b.*)$", stmt, re.S)
    if m:
        return f"from{m.group(1)}{NS}.{m.group(2)}{m.group(3)}{m.group(4)}"
    m = re.match(r"import(\s+)(.*?)(\s*(?:#.*)?)$", stmt, re.S)
    if not m:
        return stmt
    body, tail = m.group(2), m.group(3)
    plain, ours_bare, ours = [], [], []
    for item in (s.strip() for s in body.split(",")):
        name = item.split()[0]
        top = name.split(".")[0]
        if top not in PACKAGES:
            plain.append(item)
        elif " as " in item:
            ours.append(f"import {NS}.{item}")
        elif "." in name:
            ours.append(f"import {NS}.{name}")
            ours_bare.append(top)
        else:
            ours_bare.append(name)
    if not ours_bare and not ours:
        return stmt
    out = []
    if plain:
        out.append("import " + ", ".join(plain))
    out.extend(ours)
    if ours_bare:
        out.append(f"from {NS} import " + ", ".join(dict.fromkeys(ours_bare)))
    return "\n".join(out) + tail


def rewrite_import_lines(text: str) -> str:
    """Import statements that stand on their own lines inside `text` (code in a string, a
    Markdown code block, a docstring example), also ``;``-separated ones on such a line."""
    lines = text.split("\n")
    for i, line in enumerate(lines):
        m = _CODE_LINE.match(line)
        if not m or not any(_IMPORT_STMT.match(p.strip()) for p in m.group("code").split(";")):
            continue
        parts = []
        for part in m.group("code").split(";"):
            lead = part[: len(part) - len(part.lstrip())]
            stmt = part.strip()
            if _IMPORT_STMT.match(stmt):
                stmt = rewrite_import_statement(stmt)
                if len(m.group("code").split(";")) > 1:
                    stmt = stmt.replace("\n", "; ")
            parts.append(lead + stmt)
        code = ";".join(parts)
        indent = m.group("indent")
        lines[i] = "\n".join(indent + s for s in code.split("\n"))
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# Python files


def rewrite_python(source: str, index: Index, line_length: int) -> str:
    """All rewrites of one Python source (imports, strings, comments).

    Two versions are made: with the functional rewrites only (imports, module paths) and with
    the prose ones too (references in docstrings, comments and messages). A line takes the
    second version's text where that stays within the line length, else the first's."""
    try:
        ast.parse(source)
    except SyntaxError:
        return source
    functional = _rewritten(source, index, prose=False)
    full = _rewritten(source, index, prose=True)
    if full == source:
        return source
    func_lines, full_lines = functional.split("\n"), full.split("\n")
    if len(func_lines) != len(full_lines):  # cannot happen: prose edits add no lines
        return functional
    return "\n".join(
        b if (len(b) <= line_length or b == a) else a
        for a, b in zip(func_lines, full_lines, strict=True)
    )


def _rewritten(source: str, index: Index, *, prose: bool) -> str:
    tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    lines = source.splitlines(keepends=True)
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line))

    def pos(row_col):
        return offsets[row_col[0] - 1] + row_col[1]

    tokens = _whole_fstrings(tokens, source, pos)
    edits: list[tuple[int, int, str]] = []
    edits += _import_edits(tokens, pos, source)
    for i, tok in enumerate(tokens):
        if tok.type == tokenize.STRING:
            new = _rewrite_string_token(tok.string, tokens, i, index, prose)
            if new != tok.string:
                edits.append((pos(tok.start), pos(tok.end), new))
        elif tok.type == tokenize.COMMENT and prose:
            new = rewrite_refs(tok.string, index)
            if new != tok.string:
                edits.append((pos(tok.start), pos(tok.end), new))
    out = source
    for start, end, new in sorted(edits, reverse=True):
        out = out[:start] + new + out[end:]
    # code that reads pyproject's package-data table by package: ["package-data"]["studies"]
    return re.sub(rf"(\[[\"']package-data[\"']\]\s*\[)([\"'])({_P})(\2\])", rf"\1\2{NS}.\3\4", out)


def _whole_fstrings(tokens, source, pos):
    """Python 3.12 tokenizes an f-string into parts (FSTRING_START ... FSTRING_END); make each
    one STRING token again, as 3.11 has it, so that one rule serves both."""
    start_type = getattr(tokenize, "FSTRING_START", None)
    if start_type is None:
        return tokens
    out, depth, first = [], 0, None
    for tok in tokens:
        if tok.type == start_type:
            depth += 1
            if depth == 1:
                first = tok
            continue
        if tok.type == tokenize.FSTRING_END:
            depth -= 1
            if depth == 0:
                text = source[pos(first.start) : pos(tok.end)]
                out.append(tokenize.TokenInfo(tokenize.STRING, text, first.start, tok.end, ""))
            continue
        if depth == 0:
            out.append(tok)
    return out


def _import_edits(tokens, pos, source):
    """Edits for ``from P... import`` and ``import P...`` statements (not relative ones)."""
    edits = []
    start_of_statement = True
    for i, tok in enumerate(tokens):
        if tok.type in (tokenize.NL, tokenize.COMMENT):
            continue
        if tok.type in (tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENCODING):
            start_of_statement = True
            continue
        if tok.type == tokenize.OP and tok.string == ";":
            start_of_statement = True
            continue
        if start_of_statement and tok.type == tokenize.NAME and tok.string == "from":
            nxt = tokens[i + 1]
            if nxt.type == tokenize.NAME and nxt.string in PACKAGES:
                edits.append((pos(nxt.start), pos(nxt.start), f"{NS}."))
        elif start_of_statement and tok.type == tokenize.NAME and tok.string == "import":
            j = i + 1
            while tokens[j].type not in (tokenize.NEWLINE, tokenize.ENDMARKER) and not (
                tokens[j].type == tokenize.OP and tokens[j].string == ";"
            ):
                j += 1
            text = source[pos(tok.start) : pos(tokens[j].start)]
            new = rewrite_import_statement(text)
            if new != text:
                indent = " " * tok.start[1]
                new = new.replace("\n", "\n" + indent)
                edits.append((pos(tok.start), pos(tokens[j].start), new))
        start_of_statement = False
    return edits


_MODULE_CALLS = {"import_module", "find_spec", "__import__", "import_fresh_module"}


def _rewrite_string_token(text: str, tokens, i: int, index: Index, prose: bool) -> str:
    m = re.match(r"([rRbBuUfF]*)('\'\'|\"\"\"|'|\")", text)
    prefix, quote = m.group(1), m.group(2)
    body = text[len(prefix) + len(quote) : len(text) - len(quote)]
    if "b" in prefix.lower():
        return text
    # the whole string is a package's name, given to an importer: importlib.import_module("doe")
    if body in PACKAGES and _called(tokens, i) in _MODULE_CALLS:
        return f"{prefix}{quote}{NS}.{body}{quote}"
    if "f" in prefix.lower():
        parts = re.split(r"(\{\{|\}\}|\{[^{}]*\})", body)
        new_parts = [
            p if p.startswith(("{", "}")) else _rewrite_string_body(p, index, prose, part=True)
            for p in parts
        ]
        # f"studies.commands.{name}": a subpackage's path before a replacement field (not
        # f"geometry.{key}", a spec field: a bare package name says nothing)
        if len(parts) > 1 and re.fullmatch(rf"({_P})(\.\w+)+\.", parts[0]):
            if parts[0].rstrip(".") in index.modules:
                new_parts[0] = f"{NS}.{parts[0]}"
        return f"{prefix}{quote}{''.join(new_parts)}{quote}"
    return f"{prefix}{quote}{_rewrite_string_body(body, index, prose)}{quote}"


def _rewrite_string_body(body: str, index: Index, prose: bool, part: bool = False) -> str:
    """`part`: a literal part of an f-string (where "geometry." + a field is a spec field)."""
    # "solver." (a module prefix, pkgutil.walk_packages(prefix=...))
    if not part and re.fullmatch(rf"({_P})\.", body):
        return f"{NS}.{body}"
    # "studies.cli:main" (an entry point)
    m = re.fullmatch(rf"({_P})((?:\.\w+)*):(\w+)", body)
    if m and (m.group(1) + m.group(2)) in index.modules:
        return f"{NS}.{body}"
    # "studies._evaluate.simulate_point", "studies.cli": the whole string is a module path
    m = re.fullmatch(rf"({_P})((?:\.\w+)+)", body)
    if m and index.resolves(m.group(1), m.group(2).split(".")[1:]):
        return f"{NS}.{body}"
    body = rewrite_import_lines(body)
    # "python -m studies.cli ...": a command line
    body = re.sub(
        rf"(-m )({_P})((?:\.\w+)+)",
        lambda k: (
            k.group(1) + NS + "." + k.group(2) + k.group(3)
            if index.resolves(k.group(2), k.group(3).split(".")[1:])
            else k.group(0)
        ),
        body,
    )
    return rewrite_refs(body, index) if prose else body


def _called(tokens, i: int) -> str | None:
    """The name of the function whose first argument the string token `i` is."""
    j = i - 1
    while j >= 0 and tokens[j].type in (tokenize.NL, tokenize.COMMENT):
        j -= 1
    if j < 1 or tokens[j].string != "(":
        return None
    return tokens[j - 1].string if tokens[j - 1].type == tokenize.NAME else None


# --------------------------------------------------------------------------------------------
# Source digests: the rename alone must not change them


NEUTRAL_HELPER = '''

def namespace_neutral(source: bytes) -> bytes:
    """Python source as it read before the packages moved under the ``screwdoe`` namespace,
    for the source digests: the ``screwdoe.`` prefix dropped (``from screwdoe.solver import x``
    -> ``from solver import x``, ``from screwdoe import doe`` -> ``import doe``). The move
    changed no code, so it changes no digest where it changed no line but the names."""
    import re

    package = rb"(?:_validation|geometry|solver|doe|surrogate|studies)"

    def bare_imports(m):  # from screwdoe import doe, studies -> import doe / import studies
        return b"\\n".join(m.group(1) + b"import " + n.strip() for n in m.group(2).split(b","))

    source = re.sub(
        rb"(?m)^([ \\t]*)from screwdoe import (" + package + rb"(?:, " + package + rb")*)$",
        bare_imports,
        source,
    )
    return re.sub(rb"(?<![\\w.])screwdoe\\.(?=" + package + rb"\\b)", b"", source)
'''

_HASHED_READ = re.compile(r"(\w+)\.update\((\w+)\.read_bytes\(\)\)")


def neutral_digests(root: Path, files: list[Path], report: Report) -> None:
    """Wrap the file reads of the source-digest loops (a ``rglob("*.py")`` loop updating a hash
    with ``path.read_bytes()``) in `namespace_neutral`, defined once in the module of the
    point-key digest and imported by the others."""
    users = []
    for path in files:
        if path.suffix != ".py" or path.parts[len(root.parts)] not in PACKAGES:
            continue
        text = path.read_text(encoding="utf-8")
        if 'rglob("*.py")' in text and (_HASHED_READ.search(text) or "namespace_neutral(" in text):
            users.append(path)
    if not users:
        report.manual.append(
            "no source-digest loop found (rglob('*.py') + .read_bytes()); "
            "check how the point keys hash the sources"
        )
        return
    home = _digest_home(root, users)
    home_module = ".".join(home.relative_to(root).with_suffix("").parts)
    for path in users:
        text = path.read_text(encoding="utf-8")
        new = _HASHED_READ.sub(r"\1.update(namespace_neutral(\2.read_bytes()))", text)
        if path == home:
            if "def namespace_neutral(" not in new:
                new = _insert_before_first_def_using(new, NEUTRAL_HELPER)
        elif "namespace_neutral" not in text:
            new = _import_inside_users(new, f"from {NS}.{home_module} import namespace_neutral")
        if new != text:
            path.write_text(new, encoding="utf-8")
            report.changed(path, "source digest reads namespace-neutral")


def digest_check(root: Path, before: dict[Path, bytes], report: Report) -> None:
    """Print the point-key source digest (geometry + solver, as studies hashes them) before and
    after the rewrite, and the files whose namespace-neutral text is not their old text."""
    import hashlib

    home = next(
        (p for p in report.files if Path(p).suffix == ".py"
         and "def namespace_neutral(" in Path(p).read_text(encoding="utf-8")),
        None,
    )  # fmt: skip
    if home is None:
        candidates = (p for p in sorted(root.rglob("*.py")) if "__pycache__" not in p.parts)
        home = next(
            (p for p in candidates if "def namespace_neutral(" in p.read_text(encoding="utf-8")),
            None,
        )
    if home is None:
        return
    text = Path(home).read_text(encoding="utf-8")
    start = text.index("def namespace_neutral(")
    end = text.find("\n\n\n", start)
    scope: dict = {}
    exec(text[start : end if end > 0 else len(text)], scope)
    neutral = scope["namespace_neutral"]
    old, new, differ = hashlib.sha256(), hashlib.sha256(), []
    for package in ("geometry", "solver"):
        for path in sorted((root / package).rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            rel = path.relative_to(root).as_posix().encode()
            was = neutral(before.get(path, path.read_bytes()))  # a second run: already renamed
            now = neutral(path.read_bytes())
            old.update(rel), old.update(was), new.update(rel), new.update(now)
            if now != was:
                differ.append(str(path.relative_to(root)))
    a, b = old.hexdigest()[:12], new.hexdigest()[:12]
    state = "unchanged" if a == b else "CHANGED by " + ", ".join(differ)
    print(f"point-key source digest (geometry, solver): {a} before, {b} after: {state}")
    if a != b:
        report.manual.append(
            "the point-key source digest changes with this rename: "
            + ", ".join(differ)
            + " differ beyond the namespace prefix (an import ruff re-wrapped, or the digest "
            "helper added to a hashed package); see README.md, 'Point keys'"
        )


def _digest_home(root: Path, users: list[Path]) -> Path:
    """The module whose digest goes into the point keys: the one hashing solver and geometry
    (solver/ when the loop lives there, since solver cannot import studies)."""
    for path in users:
        if path.parts[len(root.parts)] == "solver":
            return path
    for path in users:
        if re.search(r"^def _?source_digest\(", path.read_text(encoding="utf-8"), re.M):
            return path
    return users[0]


def _insert_before_first_def_using(text: str, helper: str) -> str:
    lines = text.split("\n")
    use = next(i for i, line in enumerate(lines) if "namespace_neutral(" in line)
    start = max(i for i in range(use + 1) if re.match(r"(def |@|class )", lines[i]))
    while start > 0 and lines[start - 1].startswith("@"):
        start -= 1
    block = helper.strip("\n").split("\n")
    return "\n".join(lines[:start] + block + ["", ""] + lines[start:])


def _import_inside_users(text: str, statement: str) -> str:
    """Add the import as the first statement of each function using `namespace_neutral`
    (after its docstring), as the digest functions import their packages lazily."""
    lines = text.split("\n")
    out, i = [], 0
    tree = ast.parse(text)
    targets = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            src = ast.get_source_segment(text, node) or ""
            if "namespace_neutral(" in src:
                body = node.body
                first = (
                    body[1]
                    if (
                        len(body) > 1
                        and isinstance(body[0], ast.Expr)
                        and isinstance(getattr(body[0], "value", None), ast.Constant)
                    )
                    else body[0]
                )
                targets.append((first.lineno - 1, " " * first.col_offset))
    targets.sort()
    for lineno, indent in targets:
        out.extend(lines[i:lineno])
        out.append(f"{indent}{statement}")
        i = lineno
    out.extend(lines[i:])
    return "\n".join(out)


# --------------------------------------------------------------------------------------------
# Markdown


def rewrite_markdown(text: str, index: Index) -> str:
    out, block, fence = [], [], None
    for line in text.split("\n"):
        if fence is None:
            m = re.match(r"^\s*(```+|~~~+)", line)
            if m:
                fence, block = m.group(1), [line]
                continue
            out.append(_markdown_line(line, index))
        else:
            block.append(line)
            if line.strip().startswith(fence) and len(block) > 1:
                out.extend(_markdown_block(block, index))
                fence = None
    if fence is not None:
        out.extend(_markdown_block(block, index))
    return "\n".join(out)


def _markdown_line(line: str, index: Index) -> str:
    def code(m):
        inner = rewrite_import_lines(m.group(2))
        return m.group(1) + inner + m.group(3)

    line = re.sub(r"(`+)([^`]+)(`+)", code, line)
    return rewrite_refs(line, index)


def _markdown_block(block: list[str], index: Index) -> list[str]:
    if any(_OTHER_COMMIT.search(line) for line in block):
        return block  # runs another commit's code: its module names
    return [rewrite_refs(rewrite_import_lines(line), index) for line in block]


# --------------------------------------------------------------------------------------------
# pyproject.toml


def _sections(text: str) -> list[list[str]]:
    """The file as [header, lines...] chunks (the first chunk's header is "")."""
    chunks = [[""]]
    for line in text.split("\n"):
        if re.match(r"^\[[^\]]+\]\s*$", line):
            chunks.append([line])
        else:
            chunks[-1].append(line)
    return chunks


def rewrite_pyproject(text: str, index: Index) -> str:
    comment = (
        "# The packages sit in the repository's top-level folders and install under one\n"
        "# namespace, screwdoe.* (PyPI has unrelated packages called geometry, solver, doe and\n"
        "# surrogate). `screwdoe` itself is a namespace package (no __init__.py). Every package\n"
        "# folder is listed (tests/test_namespace.py checks the list against the folders)."
    )
    listed = "".join(f'    "{NS}.{p}",\n' for p in index.subpackages)
    own = ["[tool.setuptools]", *comment.split("\n"), f"packages = [\n{listed}]", ""]
    mapping = ["[tool.setuptools.package-dir]", *(f'"{NS}.{p}" = "{p}"' for p in PACKAGES), ""]
    out, placed = [], False
    for chunk in _sections(text):
        header = chunk[0]
        if header in ("[tool.setuptools.packages.find]", "[tool.setuptools]"):
            if not placed:
                out.append(own)
                out.append(mapping)
                placed = True
            continue
        if header == "[tool.setuptools.package-dir]":
            continue
        if header == "[tool.setuptools.package-data]":
            chunk = [header] + [
                re.sub(rf'^"?((?:{_P})(?:\.\w+)*)"?(\s*=)', rf'"{NS}.\1"\2', line)
                for line in chunk[1:]
            ]
        if header in ("[project.scripts]", "[project.gui-scripts]") or header.startswith(
            "[project.entry-points"
        ):
            chunk = [header] + [
                re.sub(
                    rf'= "((?:{_P})(?:\.\w+)*)(:[\w.]+)?"',
                    lambda m: (
                        f'= "{NS}.{m.group(1)}{m.group(2) or ""}"'
                        if m.group(1) in index.modules
                        else m.group(0)
                    ),
                    line,
                )
                for line in chunk[1:]
            ]
        out.append(chunk)
    if not placed:
        raise SystemExit("pyproject.toml: no [tool.setuptools.packages.find] or [tool.setuptools]")
    if out and not out[0][0] and len(out[0]) == 1:
        out = out[1:]  # nothing before the first table
    text = "\n".join("\n".join(c) if c[0] else "\n".join(c[1:]) for c in out)
    if "known-first-party" not in text:
        isort = (
            "[tool.ruff.lint.isort]\n"
            "# screwdoe is a namespace package without a folder of its own: name it\n"
            f'known-first-party = ["{NS}"]\n'
        )
        m = re.search(r"\[tool\.ruff\.lint\]\n(?:(?!\[)[^\n]*\n)*", text)
        if m:
            text = text[: m.end()] + isort + "\n" + text[m.end() :]
        else:
            text = text.rstrip("\n") + "\n\n" + isort
    return text


# --------------------------------------------------------------------------------------------
# Anchored semantic edits


@dataclass
class Report:
    files: dict[str, list[str]] = field(default_factory=dict)
    manual: list[str] = field(default_factory=list)

    def changed(self, path: Path, what: str) -> None:
        self.files.setdefault(str(path), []).append(what)


def anchored(root: Path, rel: str, pairs, report: Report, *, what: str, done=None) -> None:
    """Replace each (old, new) in `rel`; an old text that is gone (and whose new text is not
    there either, nor the `done` marker) is reported as a manual step."""
    path = root / rel
    if not path.exists():
        return
    text = path.read_text(encoding="utf-8")
    new = text
    for old, repl in pairs:
        if old in new:
            new = new.replace(old, repl)
        elif repl not in new and not (done and done in new):
            report.manual.append(f"{rel}: did not find {old!r} ({what}); check it by hand")
    if new != text:
        path.write_text(new, encoding="utf-8")
        report.changed(path, what)


OLD_SITE_CHECK = '    assert not (site / "solver").exists(), list((site / "solver").rglob("*"))\n'
NEW_SITE_CHECK = (
    "    # pip may leave the emptied namespace folder behind; no package in it may remain\n"
    f'    assert not list((site / "{NS}").glob("*")), list((site / "{NS}").rglob("*"))\n'
)


def semantic_edits(root: Path, report: Report) -> None:
    quoted = ", ".join(f'"{p}"' for p in ("geometry", "solver", "doe", "surrogate", "studies"))
    anchored(
        root,
        "studies/_installation.py",
        [
            (
                f"PACKAGES = ({quoted})",
                "PACKAGES = ("
                + ", ".join(
                    f'"{NS}.{p}"' for p in ("geometry", "solver", "doe", "surrogate", "studies")
                )
                + ")",
            )
        ],
        report,
        what="the installation check looks for the namespaced packages",
        done=f'"{NS}.geometry"',
    )
    anchored(
        root,
        "surrogate/__init__.py",
        [
            (
                "f\"module 'surrogate' has no attribute {name!r}\"",
                'f"module {__name__!r} has no attribute {name!r}"',
            )
        ],
        report,
        what="AttributeError names the module as Python does",
    )
    anchored(
        root,
        "tests/studies/test_installation.py",
        [
            ('tmp_path / "site" / "solver"', f'tmp_path / "site" / "{NS}" / "solver"'),
            ("\"package 'solver'\"", f"\"package '{NS}.solver'\""),
            ("\"'geometry'\"", f"\"'{NS}.geometry'\""),
            ("\"'studies'\"", f"\"'{NS}.studies'\""),
        ],
        report,
        what="the left-over folder is screwdoe/solver in the namespace",
        done=f"\"package '{NS}.solver'\"",
    )
    anchored(
        root,
        "tests/studies/test_install.py",
        [(OLD_SITE_CHECK, NEW_SITE_CHECK)],
        report,
        what="no package is left in site-packages/screwdoe",
    )
    anchored(
        root,
        "tests/studies/test_cli_bad_input.py",
        [(
            f'        [sys.executable, "-m", "{NS}.studies.cli", "run", _spec(tmp_path), "--out", '
            'str(target)],\n',
            f'        [sys.executable, "-m", "{NS}.studies.cli", "run", _spec(tmp_path),\n'
            '         "--out", str(target)],\n',
        )],
        report,
        what="a hand-formatted (fmt: skip) command line wrapped within the line length",
    )  # fmt: skip
    readme_sections(root, report)


README_PYTHON = f"""## From Python

The packages install as one namespace, `{NS}.geometry`, `{NS}.solver`, `{NS}.doe`,
`{NS}.surrogate` and `{NS}.studies` (PyPI has unrelated packages called geometry, solver, doe
and surrogate). A study runs from Python as from the command line, into the same store:

```python
from {NS}.studies import load_results, run_study

run_study("studies/specs/horizontal-ccd.toml", out="results/", fidelity="quick", workers=2)
results = load_results("results/")
results.points  # DataFrame: one row per finished point, factors and responses
results.models["power"]  # the fitted response surface (predict, anova, equation, ...)
results.analysis.optimum  # the desirability optimum, as in the report
```

"""


def readme_sections(root: Path, report: Report) -> None:
    path = root / "README.md"
    if not path.exists():
        return
    text = path.read_text(encoding="utf-8")
    if "## From Python" in text:
        return
    if "\n## Layout" not in text:
        report.manual.append("README.md: no '## Layout' heading; add the 'From Python' section")
        return
    text = text.replace("\n## Layout", "\n" + README_PYTHON.rstrip("\n") + "\n\n## Layout", 1)
    path.write_text(text, encoding="utf-8")
    report.changed(path, "README: the namespace and the Python API")


NAMESPACE_TEST = f'''"""The packages install as one namespace, screwdoe.*: pyproject's
package list names every package folder of the repository, each package imports under the
namespace from the repository, and the bare names are not installed."""

import importlib.util
import subprocess
import sys
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("_validation", "geometry", "solver", "doe", "surrogate", "studies")


def test_every_package_folder_is_listed_under_the_namespace():
    config = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = sorted(
        ".".join(p.parent.relative_to(REPO).parts)
        for top in PACKAGES
        for p in (REPO / top).rglob("__init__.py")
        if "__pycache__" not in p.parts
    )
    assert sorted(config["packages"]) == sorted(f"{NS}.{{f}}" for f in folders)
    assert config["package-dir"] == {{f"{NS}.{{p}}": p for p in PACKAGES}}


def test_every_package_imports_under_the_namespace():
    for name in PACKAGES:
        spec = importlib.util.find_spec(f"{NS}.{{name}}")
        assert spec is not None and spec.origin is not None, name
        assert Path(spec.origin).resolve() == (REPO / name / "__init__.py").resolve()


def test_the_bare_names_are_not_installed(tmp_path):
    """Outside the repository (whose root is on sys.path in a test run from it), none of the
    bare names imports from this repository: they are not installed."""
    code = (
        "import importlib.util, sys\\n"
        "for name in sys.argv[2:]:\\n"
        "    spec = importlib.util.find_spec(name)\\n"
        "    where = spec and (spec.origin or str(list(spec.submodule_search_locations)))\\n"
        "    if where and sys.argv[1] in where:\\n"
        "        print(name, where)\\n"
    )
    done = subprocess.run(
        [sys.executable, "-I", "-c", code, str(REPO), *PACKAGES],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == ""
'''


def namespace_test(root: Path, report: Report) -> None:
    path = root / "tests" / "test_namespace.py"
    if path.exists():
        return
    path.write_text(NAMESPACE_TEST, encoding="utf-8")
    report.changed(path, "new: package list and namespace checks")


# --------------------------------------------------------------------------------------------


def checkout_files(root: Path) -> list[Path]:
    """Files of the checkout: git's tracked and untracked-not-ignored ones, else a walk."""
    try:
        out = subprocess.run(
            [
                "git",
                "-C",
                str(root),
                "ls-files",
                "-z",
                "--cached",
                "--others",
                "--exclude-standard",
            ],
            capture_output=True,
            check=True,
        ).stdout.decode()
        files = [root / f for f in out.split("\0") if f]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for path in root.rglob("*"):
            rel = path.relative_to(root).parts
            if any(p in _EXCLUDED_DIRS or p.endswith(".egg-info") for p in rel):
                continue
            files.append(path)
    own = Path(__file__).resolve().parent  # this tool's folder: its rules are not code to move
    return sorted(
        p for p in set(files)
        if p.is_file() and not any(part.endswith(".egg-info") for part in p.parts)
        and not (p.parent / "pyvenv.cfg").exists() and not p.resolve().is_relative_to(own)
    )  # fmt: skip


def line_length(pyproject: str) -> int:
    m = re.search(r"^line-length\s*=\s*(\d+)", pyproject, re.M)
    return int(m.group(1)) if m else 100


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("root", nargs="?", default=".", help="the checkout's root")
    parser.add_argument("--dry-run", action="store_true", help="report, write nothing")
    parser.add_argument("--no-ruff", action="store_true", help="skip ruff's import sort/format")
    args = parser.parse_args(argv)
    root = Path(args.root).resolve()
    if not (root / "pyproject.toml").is_file():
        raise SystemExit(f"{root}: no pyproject.toml")
    if args.dry_run:
        tmp = Path(subprocess.run(["mktemp", "-d"], capture_output=True, text=True).stdout.strip())
        skip = shutil.ignore_patterns("*.egg-info", "__pycache__", "build")
        shutil.copytree(root, tmp / "co", ignore=skip, symlinks=True)
        root = tmp / "co"
    index = build_index(root)
    report = Report()
    before = {
        p: p.read_bytes()
        for package in ("geometry", "solver")
        for p in (root / package).rglob("*.py")
        if "__pycache__" not in p.parts
    }
    pyproject = root / "pyproject.toml"
    text = pyproject.read_text(encoding="utf-8")
    limit = line_length(text)
    new = rewrite_pyproject(text, index)
    if new != text:
        pyproject.write_text(new, encoding="utf-8")
        report.changed(pyproject, "packages, package-dir, package-data, script, isort")

    files = checkout_files(root)
    changed_py = []
    for path in files:
        if path.suffix == ".py":
            text = path.read_text(encoding="utf-8")
            new = rewrite_python(text, index, limit)
            if new != text:
                path.write_text(new, encoding="utf-8")
                report.changed(path, "imports / module paths")
                changed_py.append(path)
        elif path.suffix == ".md":
            text = path.read_text(encoding="utf-8")
            new = rewrite_markdown(text, index)
            if new != text:
                path.write_text(new, encoding="utf-8")
                report.changed(path, "module references")
    neutral_digests(root, files, report)
    semantic_edits(root, report)
    namespace_test(root, report)

    touched = sorted({Path(p) for p in report.files if p.endswith(".py")})
    if touched and not args.no_ruff:
        ruff = shutil.which("ruff") or None
        cmd = [ruff] if ruff else [sys.executable, "-m", "ruff"]
        names = [str(p) for p in touched]
        for step in (["check", "--select", "I", "--fix", "--quiet"], ["format", "--quiet"]):
            done = subprocess.run([*cmd, *step, *names], cwd=root, capture_output=True, text=True)
            if done.returncode not in (0, 1):
                report.manual.append(f"ruff {' '.join(step)} failed: {done.stderr.strip()[:300]}")
        long = subprocess.run([*cmd, "check", "--select", "E501", "--quiet", *names], cwd=root,
                              capture_output=True, text=True)  # fmt: skip
        if long.stdout.strip():
            report.manual.append("lines over the line length after the rewrite:\n" + long.stdout)

    digest_check(root, before, report)
    for path, what in sorted(report.files.items()):
        print(f"changed {Path(path).relative_to(root)}: {'; '.join(dict.fromkeys(what))}")
    print(f"{len(report.files)} files changed")
    for step in report.manual:
        print(f"MANUAL: {step}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
