#!/usr/bin/env python3
"""Generates code and docs from the service declarations, their one source:

  firmware/service/declarations/param_schema.json  (the parameter-set schema)
  firmware/service/declarations/protocol.json      (the service protocol)
  firmware/app/declarations/run_config.json        (the run configuration of stereoweighd)

  service_decl.py schema|protocol cpp OUT.hpp   (run by the build)
  service_decl.py schema|protocol python OUT.py (host/src/stereoweigh/{param_schema,protocol_decl}.py, committed; checked)
  service_decl.py schema|protocol docs OUT.md   (docs/params.md, docs/protocol.md, committed; checked)
  service_decl.py config cpp|docs OUT           (run_config_decl.hpp by the build; docs/run_config.md, committed; checked)

The C++ side embeds the declaration and is driven by it at run time (the
schema validator and the message codec are tables, not hand-written code),
so the firmware cannot disagree with the host about a field.
"""

import json
import pathlib
import pprint
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
DECL = ROOT / "firmware" / "service" / "declarations"
SOURCES = {"schema": DECL / "param_schema.json", "protocol": DECL / "protocol.json",
           "config": ROOT / "firmware" / "app" / "declarations" / "run_config.json"}
PY_NAMES = {"schema": "param_schema", "protocol": "protocol_decl"}


def key_name(key):
    """calibration.image_width -> kCalibrationImageWidth"""
    return "k" + "".join(w[:1].upper() + w[1:] for w in key.replace(".", "_").split("_"))


CONFIG_CTYPE = {"str": "std::string", "path": "std::string", "enum": "std::string", "sha256": "std::string",
                "int": "int", "f64": "double", "bool": "bool"}


def config_fields(d):
    """The run configuration's fields, those that name a parameter completed from the parameter schema."""
    params = {f["key"]: f for f in json.loads(SOURCES["schema"].read_text())["fields"]}
    return [{**params[f["param"]], **f} if "param" in f else f for f in d["fields"]]


def config_cpp(rel, d, text):
    """The declaration, and the record of its values with its reader: a key is a member named after it."""
    lines = ["#pragma once", f"// Generated from {rel} by tools/gen/service_decl.py.", "#include <nlohmann/json.hpp>", "",
             "#include <string>", "", "namespace sw::app::decl {", "",
             f"inline constexpr char kRunConfigJson[] = R\"json({text})json\";", "",
             "// Every key of the run configuration, as validated (defaults filled in).", "struct RunConfigValues {"]
    fields = config_fields(d)
    member = {f["key"]: f["key"].replace(".", "_") for f in fields}
    for f in fields:
        ctype = CONFIG_CTYPE[f["type"]]
        init = "" if ctype == "std::string" else (" = false" if ctype == "bool" else " = 0")
        lines.append(f"  {ctype} {member[f['key']]}{init};  // {f['key']}")
    lines += ["};", "", "// The record from the validator's values (dotted keys; every key present).",
              "inline RunConfigValues run_config_values(const nlohmann::json& v) {", "  RunConfigValues r;"]
    lines += [f"  r.{member[f['key']]} = v.at(\"{f['key']}\").get<{CONFIG_CTYPE[f['type']]}>();" for f in fields]
    lines += ["  return r;", "}", "", "}  // namespace sw::app::decl", ""]
    return "\n".join(lines)


def cpp(kind, d):
    rel = SOURCES[kind].relative_to(ROOT)
    text = json.dumps(d, separators=(",", ":"))
    if kind == "config":
        return config_cpp(rel, d, text)
    lines = ["#pragma once", f"// Generated from {rel} by tools/gen/service_decl.py.", "#include <cstdint>", "",
             "namespace sw::service::decl {", ""]
    if kind == "schema":
        lines += [f"inline constexpr int kSchemaVersion = {d['schema_version']};",
                  f"inline constexpr char kSchemaJson[] = R\"json({text})json\";", "",
                  "}  // namespace sw::service::decl", "",
                  "// The parameter keys, so that a key misspelt in code does not compile.",
                  "namespace sw::service::key {", ""]
        lines += [f"inline constexpr char {key_name(f['key'])}[] = \"{f['key']}\";" for f in d["fields"]]
        lines += ["", "}  // namespace sw::service::key", "", "namespace sw::service::decl {"]
    else:
        lines += [f"inline constexpr int kProtocolVersion = {d['protocol_version']};",
                  f"inline constexpr int kMaxPayload = {d['max_payload']};",
                  f"inline constexpr char kProtocolJson[] = R\"json({text})json\";", "",
                  "enum class Msg : std::uint8_t {"]
        lines += [f"  k_{m['name']} = {m['type']}," for m in d["messages"]]
        lines += ["};", "", "enum class Err : std::uint16_t {"]
        lines += [f"  k_{e['name']} = {e['code']}," for e in d["errors"]]
        lines += ["};", "", "enum class ImageKind : std::uint8_t {"]
        lines += [f"  k_{k['name']} = {k['kind']}," for k in d["image_kinds"]]
        lines += ["};", f"inline constexpr int kImageKinds = {len(d['image_kinds'])};"]
    lines += ["", "}  // namespace sw::service::decl", ""]
    return "\n".join(lines)


def python(kind, d):
    rel = SOURCES[kind].relative_to(ROOT)
    return (f'"""Generated from {rel} by tools/gen/service_decl.py; do not edit."""\n\n'
            f"DECLARATION = {pprint.pformat(d, width=110, sort_dicts=False)}\n")


def enum_values(f):
    """An enum's values for a table cell (a bare | would split the cell)."""
    return ", ".join(f"`{v}`" if v else '`""`' for v in f["values"])


def docs_schema(d):
    out = [f"# {d['title']}", "", f"Schema version **{d['schema_version']}**. Generated from "
           f"`{SOURCES['schema'].relative_to(ROOT)}` by `tools/gen/service_decl.py`; do not edit.", "", d["note"], "", "Types: " + d["types"] + ".", "",
           "| key | type | default | range | unit | metrological | meaning |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for f in d["fields"]:
        rng = enum_values(f) if "values" in f else (f"{f['min']} .. {f['max']}" if "min" in f else "")
        out.append(f"| `{f['key']}` | {f['type']} | `{json.dumps(f['default'])}` | {rng} | {f.get('unit', '')} | "
                   f"{'yes' if f['metrological'] else 'no'} | {f['desc']} |")
    return "\n".join(out) + "\n"


def docs_protocol(d):
    out = [f"# {d['title']}", "", f"Protocol version **{d['protocol_version']}**, largest payload "
           f"{d['max_payload']} bytes. Generated from `{SOURCES['protocol'].relative_to(ROOT)}` by "
           "`tools/gen/service_decl.py`; do not edit. Bytes on the wire for every message are in "
           "`tests/data/protocol_vectors.json`, checked by both the C++ and the Python tests.", "",
           "## Framing", "", d["framing"], "", "| header field | type | meaning |", "| --- | --- | --- |"]
    out += [f"| {h['name']} | {h['t']} | {h['desc']} |" for h in d["header"]]
    out += ["", "Field types: " + "; ".join(f"`{k}` {v}" for k, v in d["field_types"].items()) + ".", "",
            "## Timeouts and retries", "", f"Timeout {d['timing']['timeout_ms']} ms, {d['timing']['retries']} retries: "
            + d["timing"]["note"] + ".", "", "## Messages", "", "Payload fields in order; the response has the same type "
            "with flag bit 0 set.", "", "| type | name | request | response | meaning |", "| --- | --- | --- | --- | --- |"]

    def fl(fields):
        return ", ".join(f"{x['name']}:{x['t']}" for x in fields) or "-"
    out += [f"| {m['type']} | `{m['name']}` | {fl(m['request'])} | {fl(m['response'])} | {m['desc']} |" for m in d["messages"]]
    out += ["", "## Image kinds", "", "The `kind` of message `image`: 8-bit gray pictures of the last measurement, or of the "
            "last `capture`.", "", "| kind | name | of | picture |", "| --- | --- | --- | --- |"]
    out += [f"| {k['kind']} | `{k['name']}` | {k['of']} | {k['desc']} |" for k in d["image_kinds"]]
    out += ["", "## Error codes", "", "| code | name | meaning |", "| --- | --- | --- |"]
    out += [f"| {e['code']} | `{e['name']}` | {e['desc']} |" for e in d["errors"]]
    return "\n".join(out) + "\n"


def docs_config(d):
    out = [f"# {d['title']}", "", f"Generated from `{SOURCES['config'].relative_to(ROOT)}` by "
           "`tools/gen/service_decl.py`; do not edit.", "", d["note"], "", "Types: " + d["types"] + ".", "",
           "| key | type | default | range | unit | parameter | adjusted | meaning |",
           "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for f in config_fields(d):
        rng = enum_values(f) if "values" in f else (f"{f['min']} .. {f['max']}" if "min" in f else "")
        default = "required" if f.get("required") else f"`{json.dumps(f['default'])}`"
        out.append(f"| `{f['key']}` | {f['type']} | {default} | {rng} | {f.get('unit', '')} | "
                   f"{'`' + f['param'] + '`' if 'param' in f else ''} | {f.get('adjust', '')} | {f['desc']} |")
    return "\n".join(out) + "\n"


def main():
    kind, what, dest = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
    d = json.loads(SOURCES[kind].read_text())
    if what == "cpp":
        text = cpp(kind, d)
    elif what == "python":
        text = python(kind, d)
    else:
        text = {"schema": docs_schema, "protocol": docs_protocol, "config": docs_config}[kind](d)
    dest.parent.mkdir(parents=True, exist_ok=True)
    if not dest.exists() or dest.read_text() != text:
        dest.write_text(text)


if __name__ == "__main__":
    main()
