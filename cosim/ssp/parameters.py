"""Parameter values of an SSP: parameter sets (``.ssv``, inline), parameter mappings
(``.ssm``, inline) and the bindings that apply them to an element, by the names
inside it."""

from __future__ import annotations

from cosim.core.connection import Linear
from cosim.ssp.elements import check_root, float_, kid, kids, local, needed, value, where
from cosim.ssp.structure import SSPError

__all__ = ["parameter_set", "mapping", "bindings"]



def parameter_set(ps, file) -> dict:
    """``{name: (value, unit)}`` of one ssv:ParameterSet."""
    out = {}
    block = kid(ps, "Parameters")
    for p in kids(block, "Parameter") if block is not None else ():
        name = needed(p, "name", file, "parameter set")
        out[name] = value(p, file, f"parameter '{name}'")
    return out


def mapping(root, file) -> dict:
    """``{source name: [(target name, modifiers), ...]}`` of an ssm:ParameterMapping (a
    source may map onto several targets)."""
    out: dict = {}
    for m in kids(root, "MappingEntry"):
        src, dst = m.get("source"), m.get("target")
        if not src or not dst:
            raise SSPError(file, f"mapping entry{where(m)}", f"source {src!r}, target "
                           f"{dst!r}", expected="a MappingEntry with source and target")
        mods = []
        t = kid(m, "LinearTransformation")
        if t is not None:
            mods.append(Linear(float_(file, f"mapping '{src}'", t.get("factor", 1), "factor"),
                               float_(file, f"mapping '{src}'", t.get("offset", 0), "offset")))
        elif len([k for k in kids(m) if local(k) != "Annotations"]):
            raise SSPError(file, f"mapping '{src}'", f"{local(kids(m)[0])} is not supported",
                           expected="a LinearTransformation or none")
        out.setdefault(src, []).append((dst, mods))
    return out


def bindings(el, src, owner: str) -> dict:
    """Every value the element's ParameterBindings give: ``{name: (value, unit,
    modifiers)}`` by the name inside the element (prefix removed, mapping applied);
    ``src`` the SSD's source (:class:`cosim.ssp.reader.Source`: resolves and parses
    the files bindings name)."""
    file = src.file
    out = {}
    block = kid(el, "ParameterBindings")
    for b in kids(block, "ParameterBinding") if block is not None else ():
        element = f"parameter binding of '{owner}'"
        sets = []
        if b.get("source"):
            ssv = src.resolve(b.get("source"))
            root = src.parse(ssv, element + f" ({b.get('source')})")
            check_root(root, file, "ParameterSet")
            sets.append(parameter_set(root, file))
        values = kid(b, "ParameterValues")
        for ps in kids(values, "ParameterSet") if values is not None else ():
            sets.append(parameter_set(ps, file))
        renames = {}
        m = kid(b, "ParameterMapping")
        if m is not None:
            if m.get("source"):
                root = src.parse(src.resolve(m.get("source")), element
                                 + f" ({m.get('source')})")
                check_root(root, file, "ParameterMapping")
            else:
                root = kid(m, "ParameterMapping")
            renames = mapping(root, file) if root is not None else {}
        prefix = b.get("prefix") or ""
        for values in sets:
            for name, (v, unit) in values.items():
                if prefix:  # only the parameters under the prefix, named without it
                    if not name.startswith(prefix):
                        continue
                    name = name[len(prefix):]
                for target, mods in renames.get(name, [(name, [])]):
                    out[target] = (v, unit, mods)
    return out


