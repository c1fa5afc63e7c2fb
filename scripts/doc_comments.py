#!/usr/bin/env python3
"""The public headers are the API reference (Doxyfile): their comments are Doxygen comments.

  scripts/doc_comments.py [--check] [HEADER...]   (default: include/facereg/**/*.hpp)

Turns the plain `//` comments of a header into Doxygen ones, in place: the file's opening
comment into the file's documentation (`///`, `@file` at its end), a comment line before a declaration into `///`, a comment
after a member or declaration into `///<`. Comments inside inline function bodies stay `//`.
--check changes nothing and lists the comments still plain (exit 1 if any): the docs test runs it,
so that a new header documents itself the same way.
"""
import pathlib
import re
import sys

SCOPE_OPENERS = re.compile(r"\b(namespace|struct|class|enum|union)\b")


def convert(text):
    out, plain = [], []
    scopes = []  # one entry per open brace: True for a namespace/struct/class/enum, False for code
    pending = ""  # the text since the last ';', '{' or '}' (what owns the next brace)
    in_header = True  # still in the file's opening comment
    trailing_column = -1  # where the previous line's ///< comment starts, if it has one
    for number, line in enumerate(text.split("\n"), 1):
        stripped = line.strip()
        column = line.find("//")
        comment_only = stripped.startswith("//")
        if in_header and comment_only:
            if not stripped.startswith("///"):
                plain.append(number)
                line = ("/// " + stripped[2:].strip()).rstrip()
            out.append(line)
            continue
        if in_header and out and not any("@file" in l for l in out):
            out[-1] += " @file"  # on its last line, so that no line moves (ccache still hits)
        in_header = False
        in_code = not all(scopes)
        if comment_only:
            if not in_code and not stripped.startswith("///"):
                plain.append(number)
                # A trailing comment's continuation, aligned under it, still belongs to that member.
                line = line[:column] + ("///<" if column == trailing_column else "///") + line[column + 2 :]
            trailing_column = column if stripped.startswith("///<") else -1
            out.append(line)
            continue
        code, sep, comment = line.partition("  //")
        trailing_column = -1
        if sep and not in_code and code.count('"') % 2 == 0:
            balanced = code.count("{") == code.count("}")
            if balanced and code.rstrip().endswith((";", ",", "}")) and not code.strip().startswith("}"):
                if not comment.startswith("/"):
                    plain.append(number)
                    line = code + "  ///<" + comment
                trailing_column = len(code) + 2
        for ch in code if sep else line:
            if ch == "{":
                scopes.append(bool(SCOPE_OPENERS.search(pending)))
                pending = ""
            elif ch == "}":
                if scopes:
                    scopes.pop()
                pending = ""
            elif ch == ";":
                pending = ""
            else:
                pending += ch
        pending += " "
        out.append(line)
    return "\n".join(out), plain


def main(argv):
    check = "--check" in argv
    paths = [pathlib.Path(a) for a in argv if a != "--check"]
    if not paths:
        root = pathlib.Path(__file__).resolve().parent.parent
        paths = sorted((root / "include" / "facereg").rglob("*.hpp"))
    found = 0
    for path in paths:
        text = path.read_text()
        converted, plain = convert(text)
        if check:
            for number in plain:
                print(f"{path}:{number}: plain // comment (scripts/doc_comments.py converts it)")
            found += len(plain)
        elif converted != text:
            path.write_text(converted)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
