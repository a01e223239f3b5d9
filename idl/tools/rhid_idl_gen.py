#!/usr/bin/env python3
"""Generates the vendor-neutral message structs and both vendors' conversions from the IDL.

One source of truth: idl/rhid.idl. idlc (Cyclone DDS) and fastddsgen (Fast DDS) generate the
vendor types from it; this script reads the same file and writes

  <out>/include/rhid/dds/messages.hpp   plain C++ structs (namespace rhid::msg), enums, field
                                        visitors, TypeId and TypeTraits
  <out>/cyclone_convert.cpp             neutral <-> idlc C structs, topic descriptors
  <out>/fast_convert.cpp                neutral <-> fastddsgen classes, TopicDataTypes

so that adding or changing a field is an edit of the IDL only. It understands the subset of
IDL the project uses (modules, integer constants, enums, structs of primitives, fixed arrays,
bounded strings and bounded sequences, nested structs, the annotations @final @key @nested)
and rejects everything else with file:line, as it does the project's rules (every struct
@final, keys fixed-size integers of at most 16 bytes, nothing unbounded).
"""

import argparse
import os
import re
import sys

PRIMITIVES = {
    # idl name: (neutral C++ type, idlc C type, size in bytes)
    "boolean": ("bool", "bool", 1),
    "octet": ("std::uint8_t", "uint8_t", 1),
    "int8": ("std::int8_t", "int8_t", 1),
    "uint8": ("std::uint8_t", "uint8_t", 1),
    "short": ("std::int16_t", "int16_t", 2),
    "unsigned short": ("std::uint16_t", "uint16_t", 2),
    "long": ("std::int32_t", "int32_t", 4),
    "unsigned long": ("std::uint32_t", "uint32_t", 4),
    "long long": ("std::int64_t", "int64_t", 8),
    "unsigned long long": ("std::uint64_t", "uint64_t", 8),
    "float": ("float", "float", 4),
    "double": ("double", "double", 8),
}
INTEGER_KEYS = {"octet", "int8", "uint8", "short", "unsigned short", "long", "unsigned long",
                "long long", "unsigned long long"}


class IdlError(Exception):
    pass


class Num(int):
    """An integer from the IDL that remembers how it was spelled (a constant's name)."""

    def __new__(cls, value, text):
        obj = super().__new__(cls, value)
        obj.text = text
        return obj


# ---------------------------------------------------------------------------------------------
# Lexer


class Token:
    def __init__(self, kind, text, line, comment=None):
        self.kind, self.text, self.line, self.comment = kind, text, line, comment
        self.trailing = None  # a // comment on the same line after this token


TOKEN_RE = re.compile(r"""
    (?P<ws>[ \t\r]+) | (?P<nl>\n) |
    (?P<lcomment>//[^\n]*) | (?P<bcomment>/\*.*?\*/) |
    (?P<num>0[xX][0-9a-fA-F]+|\d+) |
    (?P<id>[A-Za-z_][A-Za-z0-9_]*) |
    (?P<sym>::|[{}();<>\[\],=@:-])
""", re.VERBOSE | re.DOTALL)


def tokenize(text, path):
    tokens, line, pending, pos = [], 1, [], 0
    last_line_token = None
    while pos < len(text):
        m = TOKEN_RE.match(text, pos)
        if not m:
            raise IdlError(f"{path}:{line}: unexpected character {text[pos]!r}")
        kind, value = m.lastgroup, m.group()
        pos = m.end()
        if kind == "nl":
            line += 1
            continue
        if kind == "ws":
            continue
        if kind == "lcomment":
            body = value[2:].strip()
            if last_line_token is not None and last_line_token.line == line:
                last_line_token.trailing = body
            else:
                pending.append((line, body))
            continue
        if kind == "bcomment":
            line += value.count("\n")
            continue
        # a doc comment is the run of // lines directly above the token
        doc = [b for (l, b) in pending]
        if pending and pending[-1][0] != line - 1:
            doc = []
        tok = Token(kind, value, line, doc or None)
        pending = []
        tokens.append(tok)
        last_line_token = tok
    tokens.append(Token("eof", "", line))
    return tokens


# ---------------------------------------------------------------------------------------------
# Model


class TypeRef:
    """A member type: primitive, enum, struct, string<N> or sequence<T, N>."""

    def __init__(self, kind, name=None, bound=None, elem=None, decl=None):
        self.kind, self.name, self.bound, self.elem, self.decl = kind, name, bound, elem, decl


class Member:
    def __init__(self, name, type_, dims, key, doc, trailing, line, alias=None):
        self.name, self.type, self.dims, self.key = name, type_, dims, key
        self.doc, self.trailing, self.line = doc, trailing, line
        self.alias = alias  # the typedef the member was declared with, if any


class Typedef:
    def __init__(self, scope, name, type_, dims, doc, line):
        self.scope, self.name, self.type, self.dims, self.doc, self.line = scope, name, type_, dims, doc, line


class Enum:
    def __init__(self, scope, name, values, doc, line):
        self.scope, self.name, self.values, self.doc, self.line = scope, name, values, doc, line


class Struct:
    def __init__(self, scope, name, members, annotations, doc, line):
        self.scope, self.name, self.members = scope, name, members
        self.annotations, self.doc, self.line = annotations, doc, line

    @property
    def nested(self):
        return "nested" in self.annotations


class Const:
    def __init__(self, scope, name, idl_type, value, line):
        self.scope, self.name, self.idl_type, self.value, self.line = scope, name, idl_type, value, line


# ---------------------------------------------------------------------------------------------
# Parser


class Parser:
    def __init__(self, tokens, path):
        self.t, self.i, self.path = tokens, 0, path
        self.consts, self.enums, self.structs, self.typedefs, self.order = {}, {}, {}, {}, []

    def err(self, msg, tok=None):
        tok = tok or self.peek()
        return IdlError(f"{self.path}:{tok.line}: {msg}")

    def peek(self, k=0):
        return self.t[self.i + k]

    def next(self):
        tok = self.t[self.i]
        self.i += 1
        return tok

    def expect(self, text):
        tok = self.next()
        if tok.text != text:
            raise self.err(f"expected '{text}', found '{tok.text or 'end of file'}'", tok)
        return tok

    def ident(self):
        tok = self.next()
        if tok.kind != "id":
            raise self.err(f"expected a name, found '{tok.text}'", tok)
        return tok

    def parse(self):
        while self.peek().kind != "eof":
            self.definition([])
        return self

    def annotations(self):
        anns, first = [], None
        while self.peek().text == "@":
            at = self.next()
            first = first or at
            name = self.ident().text
            if self.peek().text == "(":
                raise self.err(f"annotation parameters are not supported (@{name}(...))")
            anns.append(name)
        return anns, first

    def definition(self, scope):
        anns, first = self.annotations()
        tok = self.peek()
        doc = (first or tok).comment
        if tok.text == "module":
            if anns:
                raise self.err("annotations on a module are not supported")
            self.next()
            name = self.ident().text
            self.expect("{")
            while self.peek().text != "}":
                self.definition(scope + [name])
            self.expect("}")
            self.expect(";")
        elif tok.text == "const":
            self.next()
            idl_type = self.type_name()
            name = self.ident().text
            self.expect("=")
            value = self.integer()
            self.expect(";")
            if idl_type not in INTEGER_KEYS:
                raise self.err(f"constant {name}: only integer constants are supported")
            self.consts[name] = Const(scope, name, idl_type, value, tok.line)
            self.order.append(self.consts[name])
        elif tok.text == "typedef":
            # Needed for array bounds and string bounds named by constants: fastddsgen 2.3
            # spells such a constant unqualified in out-of-class definitions.
            self.next()
            type_, alias_dims, _ = self.member_type()
            name = self.ident().text
            dims = self.dims()
            self.expect(";")
            if alias_dims:
                raise self.err("a typedef of a typedef'd array is not supported", tok)
            self.typedefs[name] = Typedef(scope, name, type_, dims, doc, tok.line)
            self.order.append(self.typedefs[name])
        elif tok.text == "enum":
            self.next()
            name = self.ident().text
            self.expect("{")
            values = [self.ident().text]
            while self.peek().text == ",":
                self.next()
                values.append(self.ident().text)
            self.expect("}")
            self.expect(";")
            self.enums[name] = Enum(scope, name, values, doc, tok.line)
            self.order.append(self.enums[name])
        elif tok.text == "struct":
            self.next()
            name = self.ident().text
            for a in anns:
                if a not in ("final", "nested"):
                    raise self.err(f"struct {name}: annotation @{a} is not supported here", tok)
            if "final" not in anns:
                raise self.err(f"struct {name} must be @final (Fast DDS 2.9 speaks XCDR1 only)", tok)
            self.expect("{")
            members = []
            while self.peek().text != "}":
                members.append(self.member(name))
            self.expect("}")
            self.expect(";")
            if name in self.structs:
                raise self.err(f"struct {name} defined twice", tok)
            self.structs[name] = Struct(scope, name, members, anns, doc, tok.line)
            self.order.append(self.structs[name])
        else:
            raise self.err(f"expected module, const, typedef, enum or struct, found '{tok.text}'")

    def dims(self):
        dims = []
        while self.peek().text == "[":
            self.next()
            dims.append(self.integer())
            self.expect("]")
        return dims

    def integer(self):
        tok = self.next()
        if tok.kind == "num":
            return Num(int(tok.text, 0), tok.text)
        if tok.kind == "id" and tok.text in self.consts:
            return Num(self.consts[tok.text].value, tok.text)
        raise self.err(f"expected an integer or a constant, found '{tok.text}'", tok)

    def type_name(self):
        tok = self.next()
        if tok.text == "unsigned":
            nxt = self.next()
            if nxt.text == "long" and self.peek().text == "long":
                self.next()
                return "unsigned long long"
            if nxt.text in ("long", "short"):
                return "unsigned " + nxt.text
            raise self.err("expected 'short' or 'long' after 'unsigned'", nxt)
        if tok.text == "long" and self.peek().text == "long":
            self.next()
            return "long long"
        if tok.kind != "id":
            raise self.err(f"expected a type, found '{tok.text}'", tok)
        return tok.text

    def member_type(self):
        """Returns (type, dims contributed by a typedef, typedef name or None)."""
        tok = self.peek()
        if tok.kind == "id" and tok.text in self.typedefs:
            self.next()
            td = self.typedefs[tok.text]
            return td.type, list(td.dims), td.name
        return self.plain_type(), [], None

    def plain_type(self):
        tok = self.peek()
        if tok.text == "string":
            self.next()
            if self.peek().text != "<":
                raise self.err("unbounded strings are not allowed: use string<N>")
            self.next()
            bound = self.integer()
            self.expect(">")
            return TypeRef("string", bound=bound)
        if tok.text == "sequence":
            self.next()
            self.expect("<")
            elem, elem_dims, _ = self.member_type()
            if elem_dims:
                raise self.err("sequences of arrays are not supported")
            if self.peek().text != ",":
                raise self.err("unbounded sequences are not allowed: use sequence<T, N>")
            self.next()
            bound = self.integer()
            self.expect(">")
            return TypeRef("sequence", bound=bound, elem=elem)
        name = self.type_name()
        if name in PRIMITIVES:
            return TypeRef("prim", name=name)
        if name in self.enums:
            return TypeRef("enum", name=name, decl=self.enums[name])
        if name in self.structs:
            return TypeRef("struct", name=name, decl=self.structs[name])
        raise self.err(f"unknown type '{name}' (types must be declared before use)", tok)

    def member(self, struct_name):
        anns, first = self.annotations()
        start = self.peek()
        doc = (first or start).comment
        for a in anns:
            if a != "key":
                raise self.err(f"member annotation @{a} is not supported")
        type_, alias_dims, alias = self.member_type()
        name_tok = self.ident()
        own_dims = self.dims()
        if self.peek().text == ",":
            raise self.err("declare one member per line")
        semi = self.expect(";")
        trailing = semi.trailing or name_tok.trailing
        return Member(name_tok.text, type_, own_dims + alias_dims, "key" in anns, doc, trailing, start.line,
                      alias=(alias, len(own_dims)) if alias else None)


# ---------------------------------------------------------------------------------------------
# Checks and sizes


def check(p):
    for s in p.structs.values():
        key_size = 0
        for m in s.members:
            if m.key:
                if m.type.kind != "prim" or m.type.name not in INTEGER_KEYS or m.dims:
                    raise IdlError(f"{p.path}:{m.line}: key {s.name}.{m.name} must be a fixed-size "
                                   "integer (string keys break disposes from Fast DDS)")
                size = PRIMITIVES[m.type.name][2]
                key_size = (key_size + size - 1) // size * size + size
            if m.type.kind == "sequence":
                if m.dims:
                    raise IdlError(f"{p.path}:{m.line}: arrays of sequences are not supported")
                if contains_sequence(m.type.elem) or m.type.elem.kind in ("string", "sequence"):
                    raise IdlError(f"{p.path}:{m.line}: a sequence element must not hold strings or "
                                   "sequences of its own")
            if m.type.kind == "string" and m.dims:
                raise IdlError(f"{p.path}:{m.line}: arrays of strings are not supported")
            if m.type.kind == "struct" and contains_sequence(m.type) and m.dims:
                raise IdlError(f"{p.path}:{m.line}: arrays of structs holding sequences are not supported")
        if key_size > 16:
            raise IdlError(f"{p.path}:{s.line}: the key of {s.name} is {key_size} bytes; at most 16 "
                           "(larger keys are hashed with MD5 and Cyclone drops Fast DDS disposes)")


def contains_sequence(t):
    if isinstance(t, Struct):
        return any(contains_sequence(m.type) for m in t.members)
    if t.kind == "sequence":
        return True
    if t.kind == "struct":
        return contains_sequence(t.decl)
    return False


class Cdr:
    """Maximum XCDR1 size, alignment counted from the start of the payload."""

    def __init__(self):
        self.pos = 0

    def prim(self, size):
        self.pos = (self.pos + size - 1) // size * size + size

    def type(self, t, dims=()):
        count = 1
        for d in dims:
            count *= d
        for _ in range(count):
            if t.kind == "prim":
                self.prim(PRIMITIVES[t.name][2])
            elif t.kind == "enum":
                self.prim(4)
            elif t.kind == "string":
                self.prim(4)
                self.pos += t.bound + 1
            elif t.kind == "sequence":
                self.prim(4)
                for _ in range(t.bound):
                    self.type(t.elem)
            elif t.kind == "struct":
                for m in t.decl.members:
                    self.type(m.type, m.dims)


def max_size(s):
    c = Cdr()
    for m in s.members:
        c.type(m.type, m.dims)
    return c.pos


# ---------------------------------------------------------------------------------------------
# Names


def enum_cpp_names(e):
    values = e.values
    prefix = os.path.commonprefix(values)
    prefix = prefix[: prefix.rfind("_") + 1] if "_" in prefix else ""
    if any(not v[len(prefix):] or v[len(prefix)].isdigit() for v in values):
        prefix = ""
    return ["".join(w.capitalize() for w in v[len(prefix):].split("_")) for v in values]


def c_name(scope, name):
    return "_".join(scope + [name])


def fast_name(scope, name):
    return "::" + "::".join(scope + [name])


def idl_name(scope, name):
    return "::".join(scope + [name])


def spell(n):
    return getattr(n, "text", str(n))


def neutral_type(t):
    if t.kind == "prim":
        return PRIMITIVES[t.name][0]
    if t.kind in ("enum", "struct"):
        return t.name
    if t.kind == "string":
        return f"rhid::dds::BoundedString<{spell(t.bound)}>"
    if t.kind == "sequence":
        return f"rhid::dds::BoundedSequence<{neutral_type(t.elem)}, {spell(t.bound)}>"
    raise AssertionError(t.kind)


def neutral_member_type(m):
    if m.alias:
        name, own = m.alias
        ty, dims = name, m.dims[:own]
    else:
        ty, dims = neutral_type(m.type), m.dims
    for d in reversed(dims):
        ty = f"std::array<{ty}, {spell(d)}>"
    return ty


def neutral_typedef(td):
    ty = neutral_type(td.type)
    for d in reversed(td.dims):
        ty = f"std::array<{ty}, {spell(d)}>"
    return ty


def c_elem_type(t):
    if t.kind == "prim":
        return PRIMITIVES[t.name][1]
    if t.kind in ("enum", "struct"):
        return c_name(t.decl.scope, t.name)
    raise AssertionError(t.kind)


# ---------------------------------------------------------------------------------------------
# Neutral header


def comment_lines(doc, indent):
    return [f"{indent}// {line}".rstrip() for line in (doc or [])]


def gen_messages(p, idl_rel):
    topics = [s for s in p.structs.values() if not s.nested]
    out = [
        f"// Generated by idl/tools/rhid_idl_gen.py from {idl_rel}. Do not edit: change the IDL.",
        "// Plain C++ message structs, independent of both DDS vendors, one per IDL struct, with",
        "// the same field names. Fixed arrays are std::array, bounded strings and sequences hold",
        "// their storage inline (no heap), enums are scoped.",
        "#pragma once",
        "",
        "#include <array>",
        "#include <concepts>",
        "#include <cstddef>",
        "#include <cstdint>",
        "#include <string_view>",
        "#include <type_traits>",
        "",
        '#include "rhid/dds/bounded.hpp"',
        '#include "rhid/dds/traits.hpp"',
        "",
        "namespace rhid::msg {",
        "",
    ]
    for item in p.order:
        if isinstance(item, Const):
            out.append(f"inline constexpr {PRIMITIVES[item.idl_type][0]} {item.name} = {item.value};")
    out.append("")
    for item in p.order:
        if isinstance(item, Typedef):
            out += comment_lines(item.doc, "")
            out.append(f"using {item.name} = {neutral_typedef(item)};")
            out.append("")
        elif isinstance(item, Enum):
            out += comment_lines(item.doc, "")
            names = enum_cpp_names(item)
            body = ", ".join(f"{n} = {i}" for i, n in enumerate(names))
            out.append(f"enum class {item.name} : std::int32_t {{ {body} }};")
            out.append("")
        elif isinstance(item, Struct):
            out += comment_lines(item.doc, "")
            out.append(f"struct {item.name} {{")
            for m in item.members:
                out += comment_lines(m.doc, "  ")
                note = []
                if m.key:
                    note.append("key")
                if m.trailing:
                    note.append(m.trailing)
                tail = ("  // " + "; ".join(note)) if note else ""
                out.append(f"  {neutral_member_type(m)} {m.name}{{}};{tail}")
            out.append("")
            out.append(f"  bool operator==(const {item.name}&) const = default;")
            out.append("};")
            out.append("")
            out.append("// Calls v(name, field, FieldInfo) for every field, in IDL order.")
            out.append("template <class Self, class V>")
            out.append(f"  requires std::same_as<std::remove_const_t<Self>, {item.name}>")
            out.append("constexpr void visitFields(Self& m, V&& v) {")
            for m in item.members:
                out.append(f'  v("{m.name}", m.{m.name}, rhid::dds::FieldInfo{{{"true" if m.key else "false"}}});')
            out.append("}")
            out.append("")
    out.append("}  // namespace rhid::msg")
    out.append("")
    out.append("namespace rhid::dds {")
    out.append("")
    out.append("// Every topic type (IDL structs that are not @nested), in IDL order.")
    out.append("enum class TypeId : int { " + ", ".join(s.name for s in topics) + " };")
    out.append(f"inline constexpr std::size_t kNumTypes = {len(topics)};")
    out.append(f"inline constexpr std::array<TypeId, kNumTypes> kAllTypes = {{"
               + ", ".join(f"TypeId::{s.name}" for s in topics) + "};")
    out.append("")
    for s in p.structs.values():
        keyed = any(m.key for m in s.members)
        out.append("template <>")
        out.append(f"struct TypeTraits<msg::{s.name}> {{")
        if not s.nested:
            out.append(f"  static constexpr TypeId id = TypeId::{s.name};")
        out.append(f"  static constexpr bool is_topic_type = {'false' if s.nested else 'true'};")
        out.append(f'  static constexpr std::string_view name = "{s.name}";')
        out.append(f'  static constexpr std::string_view idl_name = "{idl_name(s.scope, s.name)}";')
        out.append(f"  static constexpr bool keyed = {'true' if keyed else 'false'};")
        out.append(f"  // Largest XCDR1 payload (without the 4-byte encapsulation header).")
        out.append(f"  static constexpr std::size_t max_serialized_size = {max_size(s)};")
        out.append("};")
        out.append("")
    for e in p.enums.values():
        names = enum_cpp_names(e)
        out.append("template <>")
        out.append(f"struct EnumTraits<msg::{e.name}> {{")
        out.append(f'  static constexpr std::string_view idl_name = "{idl_name(e.scope, e.name)}";')
        out.append(f"  static constexpr std::array<std::string_view, {len(names)}> names = {{"
                   + ", ".join(f'"{n}"' for n in names) + "};")
        out.append("};")
        out.append("")
    out.append("// Calls f.template operator()<T>() for every topic type T, in IDL order.")
    out.append("template <class F>")
    out.append("void forEachTopicType(F&& f) {")
    for s in topics:
        out.append(f"  f.template operator()<msg::{s.name}>();")
    out.append("}")
    out.append("")
    out.append("// Calls f.template operator()<T>() for the topic type with this id.")
    out.append("template <class F>")
    out.append("decltype(auto) withTopicType(TypeId id, F&& f) {")
    out.append("  switch (id) {")
    for s in topics[:-1]:
        out.append(f"    case TypeId::{s.name}: return f.template operator()<msg::{s.name}>();")
    out.append("    default: break;")
    out.append("  }")
    out.append(f"  return f.template operator()<msg::{topics[-1].name}>();")
    out.append("}")
    out.append("")
    out.append("}  // namespace rhid::dds")
    out.append("")
    return "\n".join(out)


# ---------------------------------------------------------------------------------------------
# Conversions


class Emitter:
    def __init__(self):
        self.lines, self.depth, self.counter = [], 2, 0

    def line(self, text):
        self.lines.append("  " * self.depth + text)

    def loop_var(self):
        self.counter += 1
        return f"i{self.counter}"


def emit_dims(em, dims, src, dst, body):
    if not dims:
        body(src, dst)
        return
    i = em.loop_var()
    em.line(f"for (std::size_t {i} = 0; {i} < {dims[0]}; ++{i}) {{")
    em.depth += 1
    emit_dims(em, dims[1:], f"{src}[{i}]", f"{dst}[{i}]", body)
    em.depth -= 1
    em.line("}")


# Cyclone: idlc C structs. Sequence buffers live in the SampleBuffer (no heap per write).

def cy_to(em, t, src, dst, buffers, path):
    if t.kind == "prim":
        em.line(f"{dst} = {src};")
    elif t.kind == "enum":
        em.line(f"{dst} = static_cast<{c_elem_type(t)}>(static_cast<std::int32_t>({src}));")
    elif t.kind == "string":
        em.line(f"copyString({dst}, {src});")
    elif t.kind == "struct":
        for m in t.decl.members:
            emit_dims(em, m.dims, f"{src}.{m.name}", f"{dst}.{m.name}",
                      lambda s, d, m=m: cy_to(em, m.type, s, d, buffers, path + [m.name]))
    elif t.kind == "sequence":
        buf = "buf_" + "_".join(path)
        buffers.append((f"std::array<{c_elem_type(t.elem)}, {t.bound}>", buf))
        em.line(f"{dst}._maximum = {t.bound};")
        em.line(f"{dst}._length = static_cast<std::uint32_t>({src}.size());")
        em.line(f"{dst}._buffer = {buf}.data();")
        em.line(f"{dst}._release = false;")
        i = em.loop_var()
        em.line(f"for (std::size_t {i} = 0; {i} < {src}.size(); ++{i}) {{")
        em.depth += 1
        cy_to(em, t.elem, f"{src}[{i}]", f"{dst}._buffer[{i}]", buffers, path + ["elem"])
        em.depth -= 1
        em.line("}")


def cy_from(em, t, src, dst):
    if t.kind == "prim":
        em.line(f"{dst} = {src};")
    elif t.kind == "enum":
        em.line(f"{dst} = static_cast<msg::{t.name}>(static_cast<std::int32_t>({src}));")
    elif t.kind == "string":
        em.line(f"copyString({dst}, {src});")
    elif t.kind == "struct":
        for m in t.decl.members:
            emit_dims(em, m.dims, f"{src}.{m.name}", f"{dst}.{m.name}",
                      lambda s, d, m=m: cy_from(em, m.type, s, d))
    elif t.kind == "sequence":
        n = em.loop_var()
        em.line(f"const std::size_t {n}n = std::min<std::size_t>({src}._length, {t.bound});")
        em.line(f"{dst}.resize({n}n);")
        i = em.loop_var()
        em.line(f"for (std::size_t {i} = 0; {i} < {n}n; ++{i}) {{")
        em.depth += 1
        cy_from(em, t.elem, f"{src}._buffer[{i}]", f"{dst}[{i}]")
        em.depth -= 1
        em.line("}")


def struct_ref(s):
    return TypeRef("struct", name=s.name, decl=s)


def cy_read_storage(t, dst, path, out, in_sequence=False):
    """For a read sample: every sequence in t gets a buffer at its bound. Appends
    (buffer type, buffer name, sequence expression, bound) to out."""
    if t.kind == "struct":
        for m in t.decl.members:
            if m.dims and contains_sequence(m.type):
                raise SystemExit(f"rhid_idl_gen: {m.name}: an array of sequences is not supported")
            cy_read_storage(m.type, f"{dst}.{m.name}", path + [m.name], out, in_sequence)
    elif t.kind == "sequence":
        if in_sequence:
            raise SystemExit(f"rhid_idl_gen: {'.'.join(path)}: a sequence inside a sequence is not supported")
        if contains_sequence(t.elem):
            raise SystemExit(f"rhid_idl_gen: {'.'.join(path)}: a sequence of types with sequences is not supported")
        out.append((f"std::array<{c_elem_type(t.elem)}, {t.bound}>", "buf_" + "_".join(path), dst, t.bound))


def gen_cyclone(p, idl_rel, c_header):
    topics = [s for s in p.structs.values() if not s.nested]
    out = [
        f"// Generated by idl/tools/rhid_idl_gen.py from {idl_rel}. Do not edit: change the IDL.",
        "// Neutral messages <-> Cyclone DDS (idlc C) samples.",
        "#include <algorithm>",
        "#include <array>",
        "#include <cstdint>",
        "#include <cstring>",
        "#include <memory>",
        "#include <vector>",
        "",
        '#include "cyclone_types.hpp"',
        f'#include "{c_header}"',
        '#include "rhid/dds/messages.hpp"',
        "",
        "namespace rhid::dds::cyclone {",
        "namespace {",
        "",
        "template <std::size_t N, std::size_t M>",
        "void copyString(char (&dst)[M], const BoundedString<N>& src) {",
        '  static_assert(M == N + 1, "idlc maps string<N> to char[N + 1]");',
        "  std::memcpy(dst, src.c_str(), src.size() + 1);",
        "}",
        "",
        "template <std::size_t N, std::size_t M>",
        "void copyString(BoundedString<N>& dst, const char (&src)[M]) {",
        "  dst.assignTruncated(std::string_view(src, ::strnlen(src, M)));",
        "}",
        "",
    ]
    for s in topics:
        cty = c_name(s.scope, s.name)
        em, buffers = Emitter(), []
        cy_to(em, struct_ref(s), "in", "sample_", buffers, [])
        out.append(f"class {s.name}Buffer final : public SampleBuffer {{")
        out.append(" public:")
        out.append("  const void* fromNeutral(const void* message) override {")
        out.append(f"    const auto& in = *static_cast<const msg::{s.name}*>(message);")
        out += em.lines
        out.append("    return &sample_;")
        out.append("  }")
        out.append("")
        out.append(" private:")
        out.append(f"  {cty} sample_{{}};")
        for ty, name in buffers:
            out.append(f"  {ty} {name}{{}};")
        out.append("};")
        out.append("")
        em = Emitter()
        em.depth = 1
        cy_from(em, struct_ref(s), "in", "out")
        # Samples a reader takes into: their sequences' buffers at the bound, so that Cyclone
        # deserializes without allocating (it allocates only for a sequence longer than its
        # _maximum).
        storage = []
        cy_read_storage(struct_ref(s), "samples_[k]", [], storage)
        out.append(f"class {s.name}ReadSamples final : public ReadSamples {{")
        out.append(" public:")
        out.append(f"  explicit {s.name}ReadSamples(std::size_t n) : samples_(n){''.join(f', {b}(n)' for _, b, _, _ in storage)} {{")
        if storage:
            out.append("    for (std::size_t k = 0; k < n; ++k) {")
            for _, b, seq, bound in storage:
                out.append(f"      {seq}._buffer = {b}[k].data();")
                out.append(f"      {seq}._maximum = {bound};")
                out.append(f"      {seq}._length = 0;")
                out.append(f"      {seq}._release = false;")
            out.append("    }")
        out.append("  }")
        out.append("  void* sample(std::size_t k) override { return &samples_[k]; }")
        out.append("")
        out.append(" private:")
        out.append(f"  std::vector<{cty}> samples_;")
        for ty, b, _, _ in storage:
            out.append(f"  std::vector<{ty}> {b};")
        out.append("};")
        out.append("")
        out.append(f"void {s.name}ToNeutral(const void* sample, void* message) {{")
        out.append(f"  const auto& in = *static_cast<const {cty}*>(sample);")
        out.append(f"  auto& out = *static_cast<msg::{s.name}*>(message);")
        out += em.lines
        out.append("}")
        out.append("")
    out.append("}  // namespace")
    out.append("")
    out.append("const TypeSupport& typeSupport(TypeId id) {")
    out.append("  static const std::array<TypeSupport, kNumTypes> table = {{")
    for s in topics:
        cty = c_name(s.scope, s.name)
        out.append(f"      {{&{cty}_desc, [] {{ return std::unique_ptr<SampleBuffer>(new {s.name}Buffer); }},")
        out.append(f"       [](std::size_t n) {{ return std::unique_ptr<ReadSamples>(new {s.name}ReadSamples(n)); }}, "
                   f"&{s.name}ToNeutral}},")
    out.append("  }};")
    out.append("  return table.at(static_cast<std::size_t>(id));")
    out.append("}")
    out.append("")
    out.append("}  // namespace rhid::dds::cyclone")
    out.append("")
    return "\n".join(out)


# Fast DDS: fastddsgen classes with reference accessors name().

def fa_to(em, t, src, dst):
    if t.kind == "prim":
        em.line(f"{dst} = {src};")
    elif t.kind == "enum":
        em.line(f"{dst} = static_cast<{fast_name(t.decl.scope, t.name)}>(static_cast<std::int32_t>({src}));")
    elif t.kind == "string":
        # fixed_string::assign(ptr, n) in Fast DDS 2.9.1 does not write the terminating NUL,
        # and the serializer uses c_str(): assign from the NUL-terminated C string instead.
        em.line(f"{dst} = {src}.c_str();")
    elif t.kind == "struct":
        for m in t.decl.members:
            emit_dims(em, m.dims, f"{src}.{m.name}", f"{dst}.{m.name}()",
                      lambda s, d, m=m: fa_to(em, m.type, s, d))
    elif t.kind == "sequence":
        em.line(f"{dst}.resize({src}.size());")
        i = em.loop_var()
        em.line(f"for (std::size_t {i} = 0; {i} < {src}.size(); ++{i}) {{")
        em.depth += 1
        fa_to(em, t.elem, f"{src}[{i}]", f"{dst}[{i}]")
        em.depth -= 1
        em.line("}")


def fa_from(em, t, src, dst):
    if t.kind == "prim":
        em.line(f"{dst} = {src};")
    elif t.kind == "enum":
        em.line(f"{dst} = static_cast<msg::{t.name}>(static_cast<std::int32_t>({src}));")
    elif t.kind == "string":
        em.line(f"{dst}.assignTruncated(std::string_view({src}.c_str(), {src}.size()));")
    elif t.kind == "struct":
        for m in t.decl.members:
            emit_dims(em, m.dims, f"{src}.{m.name}()", f"{dst}.{m.name}",
                      lambda s, d, m=m: fa_from(em, m.type, s, d))
    elif t.kind == "sequence":
        n = em.loop_var()
        em.line(f"const std::size_t {n}n = std::min<std::size_t>({src}.size(), {t.bound});")
        em.line(f"{dst}.resize({n}n);")
        i = em.loop_var()
        em.line(f"for (std::size_t {i} = 0; {i} < {n}n; ++{i}) {{")
        em.depth += 1
        fa_from(em, t.elem, f"{src}[{i}]", f"{dst}[{i}]")
        em.depth -= 1
        em.line("}")


def gen_fast(p, idl_rel, fast_header):
    topics = [s for s in p.structs.values() if not s.nested]
    base = os.path.splitext(fast_header)[0]
    out = [
        f"// Generated by idl/tools/rhid_idl_gen.py from {idl_rel}. Do not edit: change the IDL.",
        "// Neutral messages <-> Fast DDS (fastddsgen) samples.",
        "#include <algorithm>",
        "#include <array>",
        "#include <cstdint>",
        "#include <memory>",
        "#include <string_view>",
        "",
        '#include "fast_types.hpp"',
        f'#include "{fast_header}"',
        f'#include "{base}PubSubTypes.h"',
        '#include "rhid/dds/messages.hpp"',
        "",
        "namespace rhid::dds::fast {",
        "namespace {",
        "",
    ]
    for s in topics:
        fty = fast_name(s.scope, s.name)
        em = Emitter()
        fa_to(em, struct_ref(s), "in", "sample_")
        out.append(f"class {s.name}Buffer final : public SampleBuffer {{")
        out.append(" public:")
        out.append("  void* fromNeutral(const void* message) override {")
        out.append(f"    const auto& in = *static_cast<const msg::{s.name}*>(message);")
        out += em.lines
        out.append("    return &sample_;")
        out.append("  }")
        out.append("")
        out.append(" private:")
        out.append(f"  {fty} sample_;")
        out.append("};")
        out.append("")
        em = Emitter()
        em.depth = 1
        fa_from(em, struct_ref(s), "in", "out")
        out.append(f"void {s.name}ToNeutral(const void* sample, void* message) {{")
        out.append(f"  const auto& in = *static_cast<const {fty}*>(sample);")
        out.append(f"  auto& out = *static_cast<msg::{s.name}*>(message);")
        out += em.lines
        out.append("}")
        out.append("")
    out.append("}  // namespace")
    out.append("")
    out.append("const TypeSupport& typeSupport(TypeId id) {")
    out.append("  static const std::array<TypeSupport, kNumTypes> table = {{")
    for s in topics:
        fty = fast_name(s.scope, s.name)
        out.append(f"      {{[]() -> eprosima::fastdds::dds::TopicDataType* {{ return new {fty}PubSubType(); }},")
        out.append(f"       [] {{ return std::unique_ptr<SampleBuffer>(new {s.name}Buffer); }}, &{s.name}ToNeutral}},")
    out.append("  }};")
    out.append("  return table.at(static_cast<std::size_t>(id));")
    out.append("}")
    out.append("")
    out.append("}  // namespace rhid::dds::fast")
    out.append("")
    return "\n".join(out)


# ---------------------------------------------------------------------------------------------


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--idl", required=True, help="the IDL file")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--idl-name", default=None, help="how to name the IDL in generated comments")
    ap.add_argument("--c-header", default=None, help="header idlc generates (default <idl base>.h)")
    ap.add_argument("--fast-header", default=None, help="header fastddsgen generates (default <idl base>.h)")
    args = ap.parse_args()
    base = os.path.splitext(os.path.basename(args.idl))[0]
    idl_rel = args.idl_name or os.path.basename(args.idl)
    try:
        with open(args.idl) as f:
            text = f.read()
        p = Parser(tokenize(text, args.idl), args.idl).parse()
        check(p)
        if not any(not s.nested for s in p.structs.values()):
            raise IdlError(f"{args.idl}: no topic type (every struct is @nested)")
    except (IdlError, OSError) as e:
        print(f"rhid_idl_gen: error: {e}", file=sys.stderr)
        return 1
    write(os.path.join(args.out, "include", "rhid", "dds", "messages.hpp"), gen_messages(p, idl_rel))
    write(os.path.join(args.out, "cyclone_convert.cpp"),
                     gen_cyclone(p, idl_rel, args.c_header or base + ".h"))
    write(os.path.join(args.out, "fast_convert.cpp"),
                     gen_fast(p, idl_rel, args.fast_header or base + ".h"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
