#!/usr/bin/env python3
"""Generates docs/dbus-api.md, the D-Bus API reference, from the introspection XML in dbus/*.xml.

The XML is the contract: every member's documentation is the comment right before it, and the comment
before <node> describes the interface as a whole. This script only reformats those comments.

    python3 scripts/gen-dbus-doc.py                  # rewrite docs/dbus-api.md
    python3 scripts/gen-dbus-doc.py --check          # exit 1 (and show a diff) if docs/dbus-api.md is stale
    python3 scripts/gen-dbus-doc.py --out - X.xml    # print the reference of the given files

Python 3 standard library only (the ctest docs.dbus_api_in_step runs --check).
"""
import argparse
import difflib
import os
import re
import sys
import textwrap
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASIC = {
    "y": "byte", "b": "boolean", "n": "int16", "q": "uint16", "i": "int32", "u": "uint32", "x": "int64",
    "t": "uint64", "d": "double", "s": "string", "o": "object path", "g": "signature", "h": "unix fd",
    "v": "variant",
}


def describe_type(sig):
    """A D-Bus type signature in words: 'a(st(ddd))' -> 'array of (string, uint64, (double, double, double))'."""
    def one(i):
        c = sig[i]
        if c in BASIC:
            return BASIC[c], i + 1
        if c == "a":
            if sig[i + 1] == "{":
                k, j = one(i + 2)
                v, j = one(j)
                return "dict of %s → %s" % (k, v), j + 1
            inner, j = one(i + 1)
            return "array of " + inner, j
        if c == "(":
            parts, j = [], i + 1
            while sig[j] != ")":
                p, j = one(j)
                parts.append(p)
            return "(" + ", ".join(parts) + ")", j + 1
        raise ValueError("bad D-Bus signature %r" % sig)

    out, i = [], 0
    while i < len(sig):
        w, i = one(i)
        out.append(w)
    return ", ".join(out)


def clean_comment(text):
    """Dedents a comment; a block whose later lines are indented deeper keeps its layout (fenced)."""
    lines = text.strip("\n").split("\n")
    first = lines[0].strip()
    rest = textwrap.dedent("\n".join(lines[1:])).split("\n") if len(lines) > 1 else []
    rest = [r.rstrip() for r in rest]
    while rest and not rest[-1]:
        rest.pop()
    structured = any(r.startswith(" ") for r in rest)
    return first, rest, structured


def render_doc(text):
    if text is None:
        return "*(undocumented)*\n"
    first, rest, structured = clean_comment(text)
    if structured:
        return "```text\n" + "\n".join([first] + rest) + "\n```\n"
    return " ".join([first] + [r.strip() for r in rest if r.strip()]) + "\n"


def header_comment(raw):
    m = re.search(r"<!--(.*?)-->\s*<node", raw, re.S)
    return textwrap.dedent(m.group(1)).strip("\n") if m else None


def members_with_docs(iface):
    """(element, comment text or None) for each child element, the comment being the one right before it."""
    pending = None
    for child in iface:
        if child.tag is ET.Comment:
            pending = child.text
            continue
        yield child, pending
        pending = None


def arg_list(el, direction):
    out = []
    for a in el.findall("arg"):
        d = a.get("direction", "in" if el.tag == "method" else "out")
        if d == direction:
            out.append("%s %s" % (a.get("type"), a.get("name", "")))
    return ", ".join(out)


def render_file(path):
    raw = open(path, encoding="utf-8").read()
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.fromstring(raw, parser=parser)
    rel = os.path.relpath(path, ROOT)
    md = []
    for iface in root.findall("interface"):
        name = iface.get("name")
        md.append("## %s\n" % name)
        md.append("Source: [`%s`](../%s)\n" % (rel, rel))
        head = header_comment(raw)
        if head:
            md.append("```text\n" + head + "\n```\n")
        methods, signals, props = [], [], []
        for el, doc in members_with_docs(iface):
            {"method": methods, "signal": signals, "property": props}.get(el.tag, []).append((el, doc))
        if methods:
            md.append("### Methods\n")
            for el, doc in methods:
                outs = arg_list(el, "out")
                sig = "%s(%s)%s" % (el.get("name"), arg_list(el, "in"), " → (" + outs + ")" if outs else "")
                md.append("#### `%s`\n" % sig)
                md.append(render_doc(doc))
        if signals:
            md.append("### Signals\n")
            for el, doc in signals:
                md.append("#### `%s(%s)`\n" % (el.get("name"), arg_list(el, "out")))
                for a in el.findall("arg"):
                    md.append("- `%s` `%s`: %s" % (a.get("name"), a.get("type"), describe_type(a.get("type"))))
                md.append("")
                md.append(render_doc(doc))
        if props:
            md.append("### Properties\n")
            md.append("| property | type | access | PropertiesChanged |")
            md.append("|---|---|---|---|")
            for el, _ in props:
                emits = "true"
                for ann in el.findall("annotation"):
                    if ann.get("name") == "org.freedesktop.DBus.Property.EmitsChangedSignal":
                        emits = ann.get("value")
                md.append("| [`%s`](#%s) | `%s` (%s) | %s | %s |" % (
                    el.get("name"), (name + "-" + el.get("name")).lower().replace(".", ""), el.get("type"),
                    describe_type(el.get("type")), el.get("access"), emits))
            md.append("")
            for el, doc in props:
                md.append('<a id="%s"></a>' % (name + "-" + el.get("name")).lower().replace(".", ""))
                md.append("#### `%s` : `%s`\n" % (el.get("name"), el.get("type")))
                md.append(render_doc(doc))
    return "\n".join(md)


def generate(paths):
    parts = [
        "# magcald D-Bus API reference\n",
        "<!-- GENERATED by scripts/gen-dbus-doc.py from %s. Do not edit: edit the XML and run\n"
        "     `python3 scripts/gen-dbus-doc.py`; the test docs.dbus_api_in_step fails when this file is stale. -->\n"
        % ", ".join(os.path.relpath(p, ROOT) for p in paths),
        "Bus name `org.magcald.Magcald1` (system bus by default; `[dbus] bus` in magcald.conf). Objects:\n",
        "| object path | interfaces |",
        "|---|---|",
        "| `/org/magcald/Magcald1` | `org.magcald.Manager1`, `org.freedesktop.DBus.ObjectManager`, "
        "`org.freedesktop.DBus.Properties`, `org.freedesktop.DBus.Introspectable`, `org.freedesktop.DBus.Peer` |",
        "| `/org/magcald/Magcald1/sensors/<name>` | `org.magcald.Sensor1`, `org.freedesktop.DBus.Properties`, "
        "`org.freedesktop.DBus.Introspectable`, `org.freedesktop.DBus.Peer` |",
        "",
        "Examples to paste (busctl, gdbus) are in the [README](../README.md#the-d-bus-api).\n",
    ]
    for p in paths:
        parts.append(render_file(p))
    return "\n".join(parts).rstrip("\n") + "\n"


def main():
    ap = argparse.ArgumentParser(description="Generate docs/dbus-api.md from dbus/*.xml")
    ap.add_argument("xml", nargs="*", help="introspection files (default: dbus/*.xml, sorted)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "dbus-api.md"), help="output file, - for stdout")
    ap.add_argument("--check", action="store_true", help="compare with --out instead of writing it")
    a = ap.parse_args()
    paths = a.xml or sorted(os.path.join(ROOT, "dbus", f) for f in os.listdir(os.path.join(ROOT, "dbus")) if f.endswith(".xml"))
    paths = [os.path.abspath(p) for p in paths]
    text = generate(paths)
    if a.check:
        try:
            old = open(a.out, encoding="utf-8").read()
        except OSError as e:
            print("gen-dbus-doc: %s: %s" % (a.out, e.strerror), file=sys.stderr)
            return 1
        if old != text:
            sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), text.splitlines(True), a.out, "regenerated"))
            print("gen-dbus-doc: %s is stale: run `python3 scripts/gen-dbus-doc.py`" % a.out, file=sys.stderr)
            return 1
        print("gen-dbus-doc: %s matches %d XML file(s)" % (a.out, len(paths)))
        return 0
    if a.out == "-":
        sys.stdout.write(text)
    else:
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
        with open(a.out, "w", encoding="utf-8") as f:
            f.write(text)
        print("gen-dbus-doc: wrote %s" % a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
