#!/usr/bin/env python3
"""Holds the code to its room sizes (../docs/architecture.md): no function longer than
--max-function lines in the given folders, and no process source file longer than --max-file lines.

A function is a brace block that opens right after a parameter list (`) {`, `) const {`,
`) -> T {`, `) override {`...) at namespace or class scope; its length runs from the line of its
name to its closing brace. Lambdas and nested blocks count towards the function that holds them.

  tests/sizes/check.py [--max-function N] [--max-file N] [--files-in DIR ...] DIR ...
Exits 1 and lists every function and file over its limit.
"""
import argparse
import pathlib
import re
import sys

SOURCE = {".cpp", ".h", ".hpp", ".cc"}
CONTROL = {"if", "for", "while", "switch", "catch"}


def strip(text):
    """Comments and string/char literals blanked, newlines kept."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif c == 'R' and text.startswith('R"', i):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c); i += 1; continue
            end = ")" + m.group(1) + '"'
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path):
    text = strip(path.read_text(encoding="utf-8", errors="replace"))
    stack = []  # (kind, name, start line)
    line = 1
    for i, c in enumerate(text):
        if c == "\n":
            line += 1
        elif c == "{":
            head = text[max(0, i - 400):i]
            head = head[max(head.rfind(";"), head.rfind("{"), head.rfind("}")) + 1:]
            outer_is_scope = all(k == "scope" for k, _, _ in stack)
            kind = "block"
            if outer_is_scope:
                if re.search(r"\b(namespace|class|struct|union|enum)\b[^()]*$", head) or \
                        re.search(r'extern\s*""\s*$', head):
                    kind = "scope"
                else:
                    m = re.search(r"\)\s*(const|noexcept|override|final|mutable|&|\s)*(->[^{]*)?$", head) \
                        or re.search(r"\)\s*:\s*[^{]*$", head)  # a constructor's initializer list
                    if m:
                        words = re.findall(r"[A-Za-z_~][\w:~]*(?=\s*\()", head)
                        name = words[0] if words else "?"
                        if name not in CONTROL:
                            first = head.lstrip()
                            start = line - head.count("\n") + head[:len(head) - len(first)].count("\n")
                            kind = "function"
                            stack.append((kind, name, start))
                            continue
            stack.append((kind, "", line))
        elif c == "}" and stack:
            kind, name, start = stack.pop()
            if kind == "function":
                yield name, start, line - start + 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--max-function", type=int, default=80)
    ap.add_argument("--max-file", type=int, default=500)
    ap.add_argument("--files-in", nargs="*", default=[], help="folders whose source files are held to --max-file")
    ap.add_argument("dirs", nargs="+")
    args = ap.parse_args()
    bad = []
    for d in args.dirs:
        for p in sorted(pathlib.Path(d).rglob("*")):
            if p.suffix in SOURCE and p.is_file():
                for name, start, n in functions(p):
                    if n > args.max_function:
                        bad.append(f"{p}:{start}: function {name} has {n} lines (at most {args.max_function})")
    for d in args.files_in:
        for p in sorted(pathlib.Path(d).rglob("*")):
            if p.suffix in SOURCE and p.is_file():
                n = p.read_text(encoding="utf-8", errors="replace").count("\n")
                if n > args.max_file:
                    bad.append(f"{p}: {n} lines (at most {args.max_file})")
    for b in bad:
        print(b)
    print(f"{len(bad)} over the limits", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
