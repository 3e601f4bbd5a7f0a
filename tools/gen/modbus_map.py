#!/usr/bin/env python3
"""Generates the C++ table, the Python constants and docs/modbus.md from
firmware/app/modbus/register_map.json, the one declaration of the map.

  modbus_map.py cpp OUT.hpp      (run by the build)
  modbus_map.py python OUT.py    (host/src/stereoweigh/modbus_map.py, committed; a test checks it)
  modbus_map.py docs OUT.md      (docs/modbus.md, committed; a test checks it)
"""

import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
SRC = ROOT / "firmware" / "app" / "modbus" / "register_map.json"
WORDS = {"u16": 1, "u32": 2, "u64": 4, "f32": 2}
CTYPE = {"u16": "std::uint16_t", "u32": "std::uint32_t", "u64": "std::uint64_t", "f32": "float"}


def published_fields(m):
    """What the appliance publishes, by register name: every input register
    whose value is not its identity or another register's, and what a
    holding register mirrors."""
    fields = [(r["name"], r["type"]) for r in m["input_registers"] if "from" not in r]
    names = {n for n, _ in fields}
    fields += [(r["from"], r["type"]) for r in m["holding_registers"] if r.get("from") and r["from"] not in names]
    return fields


def encoder(m):
    """struct Published and encode_published(): the map's table turned into code."""
    ir, _ = layout(m["input_registers"])
    hr, _ = layout(m["holding_registers"])
    lines = ["// The registers' encodings (word order above).",
             "inline void put_u16(std::uint16_t* r, int a, std::uint16_t v) { r[a] = v; }",
             "inline void put_u32(std::uint16_t* r, int a, std::uint32_t v) {",
             "  r[a] = static_cast<std::uint16_t>(v >> 16);",
             "  r[a + 1] = static_cast<std::uint16_t>(v & 0xFFFF);", "}",
             "inline void put_u64(std::uint16_t* r, int a, std::uint64_t v) {",
             "  for (int k = 0; k < 4; ++k) r[a + k] = static_cast<std::uint16_t>(v >> (48 - 16 * k));", "}",
             "inline void put_f32(std::uint16_t* r, int a, float f) {", "  std::uint32_t u;",
             "  std::memcpy(&u, &f, 4);", "  put_u32(r, a, u);", "}", "",
             "// What the appliance publishes after each cycle, one member per register.", "struct Published {"]
    lines += [f"  {CTYPE[t]} {n} = 0;" for n, t in published_fields(m)]
    lines += ["};", "", "// Writes every published register (not the identity ones) into the two tables.",
              "inline void encode_published(const Published& p, std::uint16_t* ir, std::uint16_t* hr) {"]
    for r in ir:
        if r.get("from") == "identity":
            continue
        lines.append(f"  put_{r['type']}(ir, kIr_{r['name']}, p.{r.get('from', r['name'])});")
    for r in hr:
        if r.get("from"):
            lines.append(f"  put_{r['type']}(hr, kHr_{r['name']}, p.{r['from']});")
    lines += ["}", ""]
    return lines


def layout(regs):
    addr, out = 0, []
    for r in regs:
        n = r.get("words", WORDS.get(r["type"], 1))
        out.append({**r, "address": addr, "words": n})
        addr += n
    return out, addr


def cpp(m):
    ir, n_ir = layout(m["input_registers"])
    hr, n_hr = layout(m["holding_registers"])
    lines = ["#pragma once", "// Generated from firmware/app/modbus/register_map.json by tools/gen/modbus_map.py.",
             "#include <cstdint>", "#include <cstring>", "", "namespace sw::app::modbus_map {", "",
             f"inline constexpr int kMapVersion = {m['version']};",
             f"inline constexpr int kInputRegisters = {n_ir};", f"inline constexpr int kHoldingRegisters = {n_hr};", ""]
    for r in ir:
        lines.append(f"inline constexpr int kIr_{r['name']} = {r['address']};  // {r['type']} x{r['words']}: {r['desc']}")
    lines.append("")
    for r in hr:
        lines.append(f"inline constexpr int kHr_{r['name']} = {r['address']};  // {r['type']}: {r['desc']}")
    lines.append("")
    for b in m["status_bits"]:
        lines.append(f"inline constexpr std::uint16_t kStatus_{b['name']} = 1u << {b['bit']};  // {b['desc']}")
    lines.append("")
    for f in m["faults"]:
        lines.append(f"inline constexpr std::uint16_t kFault_{f['name']} = {f['code']};  // {f['desc']}")
    lines.append("")
    for b in m["inconsistency_bits"]:
        lines.append(f"inline constexpr std::uint16_t kInconsistent_{b['name']} = 1u << {b['bit']};  // {b['desc']}")
    lines.append("")
    for k, v in m["holding_registers"][0]["values"].items():
        name = {"1": "trigger", "2": "take_tare", "3": "clear_faults"}[k]
        lines.append(f"inline constexpr std::uint16_t kCommand_{name} = {k};  // {v}")
    hr_mat = next(r for r in m["holding_registers"] if r["name"] == "material")
    lines += [f"inline constexpr int kMaterialMin = {hr_mat['min']};", f"inline constexpr int kMaterialMax = {hr_mat['max']};"]
    for r in ir:
        if "value" in r and r["type"] == "string":
            lines.append(f'inline constexpr const char* kValue_{r["name"]} = "{r["value"]}";')
        elif "value" in r:
            lines.append(f"inline constexpr float kValue_{r['name']} = {r['value']}f;")
    lines += [""] + encoder(m)
    lines += ["}  // namespace sw::app::modbus_map", ""]
    return "\n".join(lines)


def python(m):
    ir, n_ir = layout(m["input_registers"])
    hr, n_hr = layout(m["holding_registers"])
    out = ['"""Generated from firmware/app/modbus/register_map.json by tools/gen/modbus_map.py; do not edit."""', "",
           f"MAP_VERSION = {m['version']}", f"INPUT_REGISTERS = {n_ir}", f"HOLDING_REGISTERS = {n_hr}", "",
           "# name: (address, type, words)", "INPUT = {"]
    out += [f"    {r['name']!r}: ({r['address']}, {r['type']!r}, {r['words']})," for r in ir]
    out += ["}", "HOLDING = {"]
    out += [f"    {r['name']!r}: ({r['address']}, {r['type']!r}, {r['words']})," for r in hr]
    out += ["}", "STATUS_BITS = {"]
    out += [f"    {b['name']!r}: {b['bit']}," for b in m["status_bits"]]
    out += ["}", "FAULTS = {"]
    out += [f"    {f['code']}: {f['name']!r}," for f in m["faults"]]
    out += ["}", "INCONSISTENCY_BITS = {"]
    out += [f"    {b['name']!r}: {b['bit']}," for b in m["inconsistency_bits"]]
    out += ["}", "COMMANDS = {'trigger': 1, 'take_tare': 2, 'clear_faults': 3}",
            f"TEST_FLOAT = {next(r['value'] for r in ir if r['name'] == 'test_float')}", ""]
    return "\n".join(out)


def docs(m):
    ir, n_ir = layout(m["input_registers"])
    hr, n_hr = layout(m["holding_registers"])
    out = [f"# {m['title']} (version {m['version']})", "",
           "Generated from `firmware/app/modbus/register_map.json` by `tools/gen/modbus_map.py`; the C++ table and",
           "the Python constants come from the same file. Addresses are 0-based protocol addresses.", "",
           f"Word order: {m['word_order']}", "", f"Consistency: {m['consistency']}", "", f"Sources: {m['sources']}", "",
           f"## Input registers (function 04), {n_ir} in all", "", "| address | name | type | words | unit | meaning |",
           "| --- | --- | --- | --- | --- | --- |"]
    out += [f"| {r['address']} | `{r['name']}` | {r['type']} | {r['words']} | {r.get('unit', '')} | {r['desc']} |" for r in ir]
    out += ["", f"## Holding registers (functions 03, 06, 16), {n_hr} in all", "", "| address | name | type | meaning |",
            "| --- | --- | --- | --- |"]
    out += [f"| {r['address']} | `{r['name']}` | {r['type']} | {r['desc']} |" for r in hr]
    out += ["", "Commands (`command`):", ""] + [f"- {k}: {v}" for k, v in m["holding_registers"][0]["values"].items()]
    out += ["", "## Status bits (`status`)", "", "| bit | name | meaning |", "| --- | --- | --- |"]
    out += [f"| {b['bit']} | `{b['name']}` | {b['desc']} |" for b in m["status_bits"]]
    out += ["", "## Fault codes (`fault_code`)", "", "| code | name | meaning |", "| --- | --- | --- |"]
    out += [f"| {f['code']} | `{f['name']}` | {f['desc']} |" for f in m["faults"]]
    out += ["", "## Inconsistency bits (`inconsistency`)", "",
            "A measurement that fails one of these gates is published with its figures, the `inconsistent` status bit",
            "and fault code, and without the `valid` bit.", "", "| bit | name | meaning |", "| --- | --- | --- |"]
    out += [f"| {b['bit']} | `{b['name']}` | {b['desc']} |" for b in m["inconsistency_bits"]]
    out += ["", "## Exceptions", "", "| code | name | when |", "| --- | --- | --- |"]
    out += [f"| {e['code']} | {e['name']} | {e['when']} |" for e in m["exceptions"]]
    out += ["", "## The server", ""] + [f"- {line}" for line in m["server"]]
    return "\n".join(out) + "\n"


def main():
    what, dest = sys.argv[1], pathlib.Path(sys.argv[2])
    m = json.loads(SRC.read_text())
    text = {"cpp": cpp, "python": python, "docs": docs}[what](m)
    dest.parent.mkdir(parents=True, exist_ok=True)
    if not dest.exists() or dest.read_text() != text:
        dest.write_text(text)


if __name__ == "__main__":
    main()
