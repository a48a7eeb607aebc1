#!/usr/bin/env python3
"""Every repository path a README or a code comment cites must exist.

usage: check_references.py REPO_ROOT [FILE...]
  With FILEs (paths relative to REPO_ROOT), only those are read; otherwise every tracked file
  (`git ls-files`, tracked and untracked but not ignored, or a walk of the tree outside build/ when REPO_ROOT is not a checkout).

What is read: Markdown files whole; in C++ sources (.hpp .cpp .h) the // and /* */ comments;
in Python the # comments and the docstrings; in shell scripts (outside here-documents), CMake files and
CMakeLists.txt the # comments. Generated files (a `do not edit` banner, or under a generated/ folder) are
left out: their generator is checked instead.

What counts as a cited path, in that text:
  1. a token that starts with a top-level folder of the repository followed by '/', e.g.
     `host_sim/report/regenerate.sh` or `weights/`: it must name a file or folder, from the
     repository root. A token that continues with a placeholder (`<`, `{`, `*`, `$`, `...`),
     e.g. `weights/contact/<schedule>/`, must have its part before the placeholder exist.
     Output locations outside the tracked top-level folders (`build/...`, `out/demo`, `runs/`)
     are not paths of the repository and are not checked;
  2. a Markdown link target `[text](target)` that is not a URL or an anchor: from the Markdown
     file's folder;
  3. a file name with a source or document ending (.hpp .cpp .h .py .sh .md .cmake) and no
     folder, e.g. `DESIGN.md` or `pd.hpp`, or a path with folders that starts with none of the
     top-level ones, e.g. `quadfx/fw/pd.hpp`: some tracked file's path must end with it.

Figures stated in two places: in a Markdown table row that names a README in backticks
(`host_sim/README.md`), every number in the row's second cell (the figure; numbers with a
decimal point or a thousands separator) must also be written in a README it names, so a
figure changed in the folder's README and not in the summary (or the other way) fails.

Prints one line per dangling reference or figure (file:line: what) and exits 1 if there is one.
"""
import os
import re
import subprocess
import sys

SOURCE_ENDINGS = (".hpp", ".cpp", ".h", ".py", ".sh", ".md", ".cmake")
PLACEHOLDER = "<{*$"


def tracked_files(root):
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-z", "--cached", "--others", "--exclude-standard"], capture_output=True, check=True).stdout
        files = [f for f in out.decode().split("\0") if f]
        if files:
            return files
    except (OSError, subprocess.CalledProcessError):
        pass
    files = []
    for d, dirs, names in os.walk(root):
        dirs[:] = [x for x in dirs if not (d == root and x in ("build", ".git"))]
        files += [os.path.relpath(os.path.join(d, n), root) for n in names]
    return sorted(files)


def generated(path, text):
    return "/generated/" in "/" + path or "do not edit" in text[:2000].lower()


def c_comments(text):
    """(line number, comment text) of // and /* */ comments, string literals skipped."""
    out, i, line, n = [], 0, 1, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
        elif c == '"' or c == "'":
            if text.startswith('R"', i - 1) and c == '"':  # raw string R"d(...)d"
                m = re.match(r'"([^(\s]*)\(', text[i:])
                if m:
                    end = text.find(")" + m.group(1) + '"', i)
                    end = n if end < 0 else end
                    line += text.count("\n", i, end)
                    i = end + 1
                    continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            i = j
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append((line, text[i + 2:j]))
            i = j
            continue
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j
            for k, part in enumerate(text[i + 2:j].split("\n")):
                out.append((line + k, part))
            line += text.count("\n", i, j)
            i = j + 2
            continue
        i += 1
    return out


def hash_comments(text, shell=False):
    """# comments; in a shell script not inside a here-document (its lines are data)."""
    out, heredoc = [], None
    for k, l in enumerate(text.split("\n"), 1):
        if heredoc is not None:
            if l.strip() == heredoc:
                heredoc = None
            continue
        h = re.search(r"<<-?\s*['\"]?(\w+)['\"]?", l) if shell else None
        if h:
            heredoc = h.group(1)
        m = re.search(r"(?:^|\s)#(?!!)(.*)$", l)
        if m and not re.match(r"\s*#\s*(include|define|if|endif|else|pragma)\b", l):
            out.append((k, m.group(1)))
    return out


def python_text(text):
    """# comments and triple-quoted strings (docstrings)."""
    out = hash_comments(text)
    for m in re.finditer(r'("""|\'\'\')(.*?)\1', text, re.S):
        start = text.count("\n", 0, m.start()) + 1
        out += [(start + k, part) for k, part in enumerate(m.group(2).split("\n"))]
    return out


def cited_text(path, text):
    if path.endswith(".md"):
        return list(enumerate(text.split("\n"), 1))
    if path.endswith((".hpp", ".cpp", ".h")):
        directives = [(k, m.group(1)) for k, l in enumerate(text.split("\n"), 1)
                      for m in [re.match(r"\s*#\s*(?:error|warning)\s+(.*)", l)] if m]
        return c_comments(text) + directives
    if path.endswith(".py"):
        return python_text(text)
    if path.endswith(".sh") or path.startswith(".ci/") or path.startswith("scripts/"):
        return hash_comments(text, shell=True)
    if path.endswith(".cmake") or os.path.basename(path) == "CMakeLists.txt":
        return hash_comments(text)
    return []


def check(root, paths):
    files = tracked_files(root)
    tops = sorted({f.split("/")[0] for f in files if "/" in f})
    top_re = re.compile(r"(?<![\w./~-])((?:%s)/[\w./+-]*)" % "|".join(re.escape(t) for t in tops))
    name_re = re.compile(r"(?<![\w./<{$-])([\w+-]+(?:/[\w.+-]+)*\.(?:%s))(?![\w/])"
                         % "|".join(e[1:] for e in SOURCE_ENDINGS))
    link_re = re.compile(r"\]\(([^)\s]+)\)")
    file_set = set(files)
    dirs = {os.path.dirname(f) for f in files}
    for f in files:
        parts = f.split("/")
        dirs.update("/".join(parts[:k]) for k in range(1, len(parts)))

    def exists(p):
        p = p.rstrip("/")
        return p in file_set or p in dirs or os.path.exists(os.path.join(root, p))

    bad = []
    for path in paths if paths else files:
        full = os.path.join(root, path)
        if not os.path.isfile(full):
            continue
        try:
            with open(full, encoding="utf-8") as fh:
                text = fh.read()
        except (UnicodeDecodeError, OSError):
            continue
        if generated(path, text):
            continue
        for line, chunk in cited_text(path, text):
            for m in top_re.finditer(chunk):
                tok = m.group(1)
                after = chunk[m.end():m.end() + 3]
                if after[:1] and after[:1] in PLACEHOLDER or after.startswith("..."):
                    tok = tok[:tok.rfind("/") + 1] if "/" in tok else tok
                if "..." in tok:  # an elided middle: the part before it
                    tok = tok[:tok.index("...")]
                tok = tok.rstrip(".,:;")
                if not exists(tok):
                    bad.append(f"{path}:{line}: {tok}")
            if path.endswith(".md"):
                for m in link_re.finditer(chunk):
                    target = m.group(1).split("#")[0]
                    if not target or re.match(r"[a-z]+:", target):
                        continue
                    rel = os.path.normpath(os.path.join(os.path.dirname(path), target))
                    if not exists(rel):
                        bad.append(f"{path}:{line}: link {m.group(1)}")
            for m in name_re.finditer(chunk):
                tok = m.group(1)
                first = tok.split("/")[0]
                if first in tops or ("/" in tok and first.isupper()):
                    continue  # a repository path (checked above), or under a placeholder (DIR/README.md)
                if not any(f == tok or f.endswith("/" + tok) for f in files):
                    bad.append(f"{path}:{line}: {tok}")
    return bad


FIGURE = re.compile(r"(?<![\w.,])(\d{1,3}(?:,\d{3})+|\d+\.\d+)(?!\w)")


def check_figures(root, paths):
    """Figures of summary table rows that the README they name does not state."""
    bad = []
    for path in paths:
        if not path.endswith(".md"):
            continue
        try:
            with open(os.path.join(root, path), encoding="utf-8") as fh:
                text = fh.read()
        except (UnicodeDecodeError, OSError):
            continue
        if generated(path, text):
            continue
        for line, row in enumerate(text.split("\n"), 1):
            cells = row.split("|")
            if not row.startswith("|") or len(cells) < 4:
                continue
            named = [r for r in re.findall(r"`((?:[\w.-]+/)*README\.md)`", row) if r != path]
            sources = ""
            for r in named:
                try:
                    with open(os.path.join(root, r), encoding="utf-8") as fh:
                        sources += fh.read()
                except OSError:
                    pass  # a missing README is reported as a dangling reference
            if not sources:
                continue
            for n in FIGURE.findall(cells[2]):
                if n not in sources:
                    bad.append(f"{path}:{line}: figure {n} is not in {', '.join(named)}")
    return bad


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__.split("\n\n")[1])
    root = sys.argv[1]
    bad = [f"dangling reference: {b}" for b in check(root, sys.argv[2:])]
    bad += [f"figure: {b}" for b in check_figures(root, sys.argv[2:] or tracked_files(root))]
    for b in bad:
        print(b)
    if bad:
        sys.exit(1)
    print(f"check_references: every cited path exists, every summary figure is in the README it names ({root})")


if __name__ == "__main__":
    main()
