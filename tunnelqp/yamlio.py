r"""Strict YAML reading for scenario files and ``--set`` values.

:class:`StrictLoader` is PyYAML's ``SafeLoader`` with two changes:

* **Duplicate keys are errors.**  YAML requires mapping keys to be unique, but PyYAML keeps the
  last value silently, so a tuning file with ``cs`` twice would run with whichever came last.
  Merge keys (``<<: *base``) may still be overridden by an explicit key.
* **YAML 1.2 floats.**  PyYAML resolves plain scalars by YAML 1.1, where a float needs a dot
  and a signed exponent: ``1e3``, ``1E-3`` and ``-.5`` are strings there.  The YAML 1.2 core
  schema reads them as numbers, and so does every other tool; an implicit resolver adds
  :math:`[-+]?(\.d+ | d+(\.d*)?)([eE][-+]?d+)?` (the 1.1 forms stay accepted).

:func:`load_yaml` parses text with it and turns every YAML error into one
:class:`~tunnelqp.errors.InvalidScenarioError` line naming the source and the line.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

import numpy as np
import yaml

from tunnelqp.errors import InvalidScenarioError

__all__ = ["StrictLoader", "load_yaml", "plain_data"]

_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class StrictLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that rejects duplicate mapping keys and reads YAML 1.2 floats."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        if isinstance(node, yaml.MappingNode):
            first: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    prev = first.get(key)
                except TypeError:  # unhashable key: SafeConstructor reports it
                    continue
                if prev is not None:
                    raise yaml.constructor.ConstructorError(
                        None, None,
                        f"duplicate key {key!r} (first at line {prev.line + 1})",
                        key_node.start_mark)
                first[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12,
                                   list("-+0123456789."))


def load_yaml(text: str, where: str) -> Any:
    """Parse ``text`` with :class:`StrictLoader`.

    Raises
    ------
    InvalidScenarioError
        ``"{where}: invalid YAML (line L): problem"`` for a syntax error or a duplicate key.
    """
    try:
        return yaml.load(text, Loader=StrictLoader)  # a SafeLoader: no arbitrary objects
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or (str(exc).splitlines() or [""])[0] \
            or type(exc).__name__
        mark = getattr(exc, "problem_mark", None)
        loc = f" (line {mark.line + 1})" if mark is not None else ""
        raise InvalidScenarioError(f"{where}: invalid YAML{loc}: {problem}") from None


def plain_data(v: Any, *, for_yaml: bool = False) -> Any:
    """``v`` as plain data: mappings, lists, bools, ints, floats, ``None`` and ``str``.

    numpy scalars and arrays become Python numbers and lists, mapping keys become strings.  For
    JSON (the default) a non-finite float becomes ``None`` and any other object its ``str``; for
    YAML (``for_yaml=True``) non-finite floats stay (YAML writes ``.inf``), an integral float
    below :math:`2^{53}` is written as an int so that scenario files read naturally, and other
    objects are left for the dumper.
    """
    if isinstance(v, Mapping):
        return {str(k): plain_data(x, for_yaml=for_yaml) for k, x in v.items()}
    if isinstance(v, np.ndarray):
        return plain_data(v.tolist(), for_yaml=for_yaml)
    if isinstance(v, (list, tuple)):
        return [plain_data(x, for_yaml=for_yaml) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if for_yaml:
            return int(v) if v.is_integer() and abs(v) < 2**53 else v
        return v if math.isfinite(v) else None
    if v is None or isinstance(v, str) or for_yaml:
        return v
    return str(v)
