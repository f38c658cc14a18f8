"""The spec's keys with their types, ranges and defaults, as a Markdown table made from the
JSON Schema (``uvs schema --ranges``; the table in docs/specs.md is this output)."""

from __future__ import annotations

import json
from typing import Any

from uvs.spec.schema import Spec


def _num(x: float) -> str:
    if x == int(x) and abs(x) < 1e5 or isinstance(x, int):
        return str(int(x))
    return f"{x:g}".replace("e+0", "e").replace("e+", "e")


def _describe(node: dict[str, Any]) -> tuple[str, str]:
    """(type, range) of one schema node (not an object)."""
    if "anyOf" in node:
        parts = [p for p in node["anyOf"] if p.get("type") != "null"]
        kind, rng = _describe(parts[0]) if parts else ("null", "")
        return (kind + " or null" if len(parts) < len(node["anyOf"]) else kind), rng
    if "enum" in node:
        return "choice", " \\| ".join(str(v) for v in node["enum"])
    kind = node.get("type", "")
    if kind in ("number", "integer"):
        lo = node.get("minimum", node.get("exclusiveMinimum"))
        hi = node.get("maximum", node.get("exclusiveMaximum"))
        left = "[" if "minimum" in node else "("
        right = "]" if "maximum" in node else ")"
        rng = f"{left}{_num(lo) if lo is not None else '-inf'}, " \
              f"{_num(hi) if hi is not None else 'inf'}{right}"
        return ("integer", rng) if kind == "integer" else ("number", rng + ", finite")
    if kind == "array":
        if "prefixItems" in node:
            items = node["prefixItems"]
            inner_kind, inner = _describe(items[0])
            return f"{len(items)} {inner_kind}s", inner
        inner_kind, inner = _describe(node.get("items", {}))
        most = f", at most {node['maxItems']}" if "maxItems" in node else ""
        least = f"at least {node['minItems']}" if "minItems" in node else ""
        count = ", ".join(x for x in (least, most.lstrip(", ")) if x)
        if not inner:
            return f"list of {inner_kind}", count
        return f"list of {inner_kind}", (f"{count}; each {inner}" if count else f"each {inner}")
    if kind == "string":
        bits = []
        if "pattern" in node:
            bits.append(f"pattern `{node['pattern']}`")
        if "maxLength" in node:
            bits.append(f"at most {node['maxLength']} characters")
        return "text", ", ".join(bits)
    return kind or "value", ""


def _rows(node: dict[str, Any], defs: dict[str, Any], prefix: str) -> list[list[str]]:
    rows = []
    for key, prop in node.get("properties", {}).items():
        path = f"{prefix}.{key}" if prefix else key
        target = prop
        ref = prop.get("$ref") or next((p.get("$ref") for p in prop.get("anyOf", [])
                                        if "$ref" in p), None)
        items_ref = prop.get("items", {}).get("$ref") if prop.get("type") == "array" else None
        name = ref or items_ref
        if name:
            sub = defs[name.split("/")[-1]]
            rows += _rows(sub, defs, path + ("[i]" if items_ref else ""))
            if items_ref:
                count = f"{prop.get('minItems', 0)} to {prop.get('maxItems', 'any number of')}"
                rows.insert(len(rows) - len(_rows(sub, defs, path + "[i]")),
                            [f"`{path}`", "list", f"{count} items", "required"])
            continue
        kind, rng = _describe(target)
        default = json.dumps(prop["default"]) if "default" in prop else "required"
        rows.append([f"`{path}`", kind, rng, default])
    return rows


def ranges_table() -> str:
    schema = Spec.model_json_schema()
    rows = _rows(schema, schema.get("$defs", {}), "")
    lines = ["| key | type | allowed | default |", "|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
