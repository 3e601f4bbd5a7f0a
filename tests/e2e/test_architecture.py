"""The house as docs/architecture.md describes it, checked against the sources.

The rooms' include rule is read from the table in docs/architecture.md (the
one place it is declared): a `#include "sw/ROOM/..."` of a room not in the
including room's row is a violation; so is a hardware library included
outside hal and app, and a thread started in core or service. Files under
firmware/app stay within 400 lines and their functions within 80.
Each check is also run on a small tree made to break it, so that it can
fail.
"""

import pathlib
import re

from conftest import ROOT

DOC = ROOT / "docs" / "architecture.md"
ROOMS = ("core", "hal", "service", "app")
SOURCES = (".cpp", ".hpp", ".h", ".cc")
HARDWARE = re.compile(r'#include\s*[<"](gpiod\.h|gpiod\.hpp|libcamera/|modbus\.h|modbus/modbus\.h)')
THREAD = re.compile(r"\bstd::j?thread\s*[({a-z_]|\bpthread_create\s*\(")
INCLUDE = re.compile(r'#include\s*"sw/([a-z_]+)/')
MAX_FILE_LINES, MAX_FUNCTION_LINES = 400, 80
HARDWARE_ROOMS = {"hal", "app"}
THREAD_FREE_ROOMS = {"core", "service"}


def allowed_includes(doc: pathlib.Path = DOC) -> dict[str, set[str]]:
    """room -> rooms it may include, from the table under 'Rooms and who may include whom'."""
    rules = {}
    for line in doc.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 2 and cells[0] in ROOMS:
            rules[cells[0]] = {r.strip() for r in cells[1].split(",")}
    return rules


def sources(root: pathlib.Path, room: str):
    base = root / "firmware" / room
    return sorted(p for p in base.rglob("*") if p.suffix in SOURCES and p.is_file())


def strip_comments(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def wall_violations(root: pathlib.Path, rules: dict[str, set[str]]) -> list[str]:
    out = []
    for room in ROOMS:
        for p in sources(root, room):
            text = strip_comments(p.read_text(errors="replace"))
            rel = p.relative_to(root)
            for other in INCLUDE.findall(text):
                if other in ROOMS and other not in rules[room]:
                    out.append(f"{rel}: {room} includes sw/{other}/")
            if room not in HARDWARE_ROOMS and HARDWARE.search(text):
                out.append(f"{rel}: a hardware library in {room}")
            if room in THREAD_FREE_ROOMS and THREAD.search(text):
                out.append(f"{rel}: a thread started in {room}")
    return out


def _code_only(text: str) -> str:
    """Comments, strings and preprocessor lines blanked; newlines kept."""
    text = strip_comments(text)
    text = re.sub(r'R"\((.*?)\)"', lambda m: '""' + "\n" * m.group(0).count("\n"), text, flags=re.S)
    text = re.sub(r'"(\\.|[^"\\\n])*"', '""', text)
    text = re.sub(r"'(\\.|[^'\\\n])'", "''", text)
    return "\n".join("" if line.lstrip().startswith("#") else line for line in text.split("\n"))


SCOPE = re.compile(r"^\s*(template\s*<.*>\s*)?(namespace|class|struct|union|enum|extern\s+\"\")\b")


def functions(text: str):
    """(head, first line, last line) of every brace block opened outside a
    function and not by a namespace, class, struct, union or enum: the
    functions (and namespace-level initialisers)."""
    stack, head, line, found = [], "", 1, []
    for ch in _code_only(text):
        if ch == "\n":
            line += 1
            head += " "
        elif ch == "{":
            if any(isinstance(e, tuple) for e in stack):
                stack.append("inner")
            elif SCOPE.match(head):
                stack.append("scope")
            else:
                stack.append((" ".join(head.split()), line))
            head = ""
        elif ch == "}":
            e = stack.pop() if stack else None
            if isinstance(e, tuple):
                found.append((e[0], e[1], line))
            head = ""
        elif ch == ";":
            head = ""
        else:
            head += ch
    return found


def size_violations(root: pathlib.Path) -> list[str]:
    out = []
    for p in sources(root, "app"):
        text = p.read_text(errors="replace")
        rel = p.relative_to(root)
        n = text.count("\n")
        if n > MAX_FILE_LINES:
            out.append(f"{rel}: {n} lines (at most {MAX_FILE_LINES})")
        for head, a, b in functions(text):
            if b - a + 1 > MAX_FUNCTION_LINES:
                out.append(f"{rel}:{a}: a function of {b - a + 1} lines (at most {MAX_FUNCTION_LINES}): {head[-60:]}")
    return out


def test_the_doc_declares_every_room():
    rules = allowed_includes()
    assert set(rules) == set(ROOMS), rules
    for room, ok in rules.items():
        assert room in ok and ok <= set(ROOMS), (room, ok)


def test_the_rooms_keep_their_walls():
    assert wall_violations(ROOT, allowed_includes()) == []


def test_app_files_and_functions_stay_small():
    assert size_violations(ROOT) == []


def _tree(tmp_path, files):
    for rel, text in files.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return tmp_path


def test_a_broken_wall_is_found(tmp_path):
    t = _tree(tmp_path, {
        "firmware/core/src/a.cpp": '#include "sw/hal/camera.hpp"\n#include "sw/core/x.hpp"\n',
        "firmware/core/src/b.cpp": "void f() { std::thread t([] {}); }\n",
        "firmware/hal/src/c.cpp": '#include "sw/app/x.hpp"\n#include <gpiod.h>\n',
        "firmware/service/src/d.cpp": '#include "sw/hal/serial_port.hpp"\n#include <modbus.h>\n',
        "firmware/service/src/e.cpp": '// #include "sw/app/x.hpp" in a comment is not an include\n',
        "firmware/app/src/f.cpp": '#include "sw/hal/camera.hpp"\n#include <modbus.h>\n',
    })
    found = wall_violations(t, allowed_includes())
    assert sorted(found) == sorted([
        "firmware/core/src/a.cpp: core includes sw/hal/",
        "firmware/core/src/b.cpp: a thread started in core",
        "firmware/hal/src/c.cpp: hal includes sw/app/",
        "firmware/service/src/d.cpp: service includes sw/hal/",
        "firmware/service/src/d.cpp: a hardware library in service",
    ]), found


def test_a_long_function_and_a_long_file_are_found(tmp_path):
    body = "\n".join(f"  x += {i};" for i in range(MAX_FUNCTION_LINES))
    short = "\n".join(f"  y += {i};" for i in range(10))
    t = _tree(tmp_path, {
        "firmware/app/src/long.cpp": f"namespace a {{\nstruct S {{\n  int f() {{\n{body}\n  }}\n}};\n}}\n",
        "firmware/app/src/ok.cpp": f'namespace a {{\nint g() {{\n  const char* s = "}}{{";\n{short}\n}}\n}}\n',
        "firmware/app/src/big.hpp": "\n" * (MAX_FILE_LINES + 1),
    })
    found = size_violations(t)
    assert len(found) == 2, found
    assert any(f.startswith("firmware/app/src/long.cpp:3: a function of 82 lines") for f in found), found
    assert any(f.startswith("firmware/app/src/big.hpp:") for f in found), found
