"""Read rl-zoo3's keyword strings (``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``) without running code.

rl-zoo3 writes ``policy_kwargs``, ``env_kwargs`` and ``normalize`` as Python expressions and
``eval``\\ s them. Here they are parsed into an AST and only a whitelist of nodes is turned
into values: numbers, strings, booleans, ``None``, lists, tuples, ``{...}`` dicts,
``dict(key=value, ...)`` calls, a unary minus or plus on a number, and the dotted names of
:data:`ALLOWED_NAMES` (activation functions and optimizers). Anything else (a call to any other
name, attribute access, subscripts, lambdas, comprehensions, operators, f-strings...) is an
error naming the field, before anything runs. Size and nesting are capped so that a hostile
string costs bounded time and memory.
"""

from __future__ import annotations

import ast
from typing import Any

__all__ = ["ALLOWED_NAMES", "LiteralError", "parse_kwargs", "parse_literal"]

MAX_CHARS = 10_000
MAX_NODES = 2_000
MAX_DEPTH = 20

# dotted name -> (module, attribute); resolved only when used, so parsing needs no torch
_TORCH_NAMES = {
    "nn.Tanh": ("torch.nn", "Tanh"),
    "nn.ReLU": ("torch.nn", "ReLU"),
    "nn.ELU": ("torch.nn", "ELU"),
    "nn.LeakyReLU": ("torch.nn", "LeakyReLU"),
    "nn.GELU": ("torch.nn", "GELU"),
    "nn.SiLU": ("torch.nn", "SiLU"),
    "nn.Sigmoid": ("torch.nn", "Sigmoid"),
    "nn.Softplus": ("torch.nn", "Softplus"),
    "nn.Identity": ("torch.nn", "Identity"),
    "optim.Adam": ("torch.optim", "Adam"),
    "optim.AdamW": ("torch.optim", "AdamW"),
    "optim.RMSprop": ("torch.optim", "RMSprop"),
    "optim.SGD": ("torch.optim", "SGD"),
}
ALLOWED_NAMES: dict[str, tuple[str, str]] = {}
for _name, _target in _TORCH_NAMES.items():
    # rl-zoo3 configs write nn.Tanh, torch.nn.Tanh, th.nn.Tanh, th.optim.Adam...
    ALLOWED_NAMES[_name] = _target
    ALLOWED_NAMES["torch." + _name] = _target
    ALLOWED_NAMES["th." + _name] = _target
del _name, _target


class LiteralError(ValueError):
    """A keyword string that is not a plain literal (or is too large); the message names the field."""


def _dotted(node: ast.AST) -> str | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return ".".join(reversed(parts))
    return None


def _resolve(name: str) -> Any:
    import importlib

    module, attr = ALLOWED_NAMES[name]
    return getattr(importlib.import_module(module), attr)


def _short(node: ast.AST) -> str:
    text = ast.unparse(node)
    return text if len(text) <= 60 else text[:57] + "..."


class _Builder:
    def __init__(self, field: str) -> None:
        self.field = field

    def fail(self, node: ast.AST, why: str) -> LiteralError:
        allowed = "numbers, strings, True/False/None, lists, tuples, {...}, dict(key=value), " + ", ".join(
            n for n in ALLOWED_NAMES if n.count(".") == 1
        )
        return LiteralError(f"{self.field}: {why} in {_short(node)!r} is not allowed; allowed: {allowed}")

    def build(self, node: ast.AST, depth: int = 0) -> Any:
        if depth > MAX_DEPTH:
            raise LiteralError(f"{self.field}: nested deeper than {MAX_DEPTH} levels")
        if isinstance(node, ast.Constant):
            if isinstance(node.value, (bool, int, float, str)) or node.value is None:
                return node.value
            raise self.fail(node, f"a {type(node.value).__name__} constant")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = self.build(node.operand, depth + 1)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise self.fail(node, "a sign on a non-number")
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.List):
            return [self.build(e, depth + 1) for e in node.elts]
        if isinstance(node, ast.Tuple):
            return tuple(self.build(e, depth + 1) for e in node.elts)
        if isinstance(node, ast.Dict):
            out = {}
            for k, v in zip(node.keys, node.values, strict=True):
                if k is None:
                    raise self.fail(node, "'**' unpacking")
                key = self.build(k, depth + 1)
                if not isinstance(key, (str, int, float, bool)) and key is not None:
                    raise self.fail(k, "a non-scalar key")
                if key in out:
                    raise LiteralError(f"{self.field}: duplicated key {key!r}")
                out[key] = self.build(v, depth + 1)
            return out
        if isinstance(node, ast.Call):
            if not (isinstance(node.func, ast.Name) and node.func.id == "dict"):
                raise self.fail(node, "a call")
            if node.args:
                raise self.fail(node, "a positional argument to dict()")
            out = {}
            for kw in node.keywords:
                if kw.arg is None:
                    raise self.fail(node, "'**' unpacking")
                if kw.arg in out:
                    raise LiteralError(f"{self.field}: duplicated key {kw.arg!r}")
                out[kw.arg] = self.build(kw.value, depth + 1)
            return out
        if isinstance(node, (ast.Attribute, ast.Name)):
            name = _dotted(node)
            if name in ALLOWED_NAMES:
                return _resolve(name)
            raise self.fail(node, f"the name {name or _short(node)!r}")
        raise self.fail(node, f"a {type(node).__name__} expression")


def parse_literal(text: Any, field: str = "value") -> Any:
    """The value of an rl-zoo3 keyword string, or ``text`` itself when it is not a string.

    Parameters
    ----------
    text
        ``"dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"``, a YAML value
        that is already a dict/list/number (returned unchanged), or None.
    field
        The config field, for error messages (``"configs/x.yaml: MDEP-v0.policy_kwargs"``).

    Raises
    ------
    LiteralError
        On anything but the whitelisted literals and names; nothing is evaluated.
    """
    if not isinstance(text, str):
        return text
    if len(text) > MAX_CHARS:
        raise LiteralError(f"{field}: {len(text)} characters; at most {MAX_CHARS}")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:
        msg = exc.msg if isinstance(exc, SyntaxError) else type(exc).__name__
        raise LiteralError(f"{field}: not a Python literal ({msg})") from None
    n = sum(1 for _ in ast.walk(tree))
    if n > MAX_NODES:
        raise LiteralError(f"{field}: {n} syntax nodes; at most {MAX_NODES}")
    return _Builder(field).build(tree.body)


def parse_kwargs(text: Any, field: str = "value") -> dict[str, Any]:
    """:func:`parse_literal` that must give a dict with string keys (None and "" give {})."""
    if text is None or (isinstance(text, str) and not text.strip()):
        return {}
    v = parse_literal(text, field)
    if not isinstance(v, dict) or not all(isinstance(k, str) for k in v):
        raise LiteralError(f"{field}: must be a dict of keyword arguments (dict(key=value, ...)), got {type(v).__name__}")
    return v
