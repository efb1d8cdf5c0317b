"""Deep read-only copies (a shared Model never changes) and their plain, JSON-ready counterparts.

:func:`freeze` turns dicts into read-only mappings (types.MappingProxyType over a private copy),
lists and tuples into tuples, sets into frozensets and NumPy arrays into read-only copies, all the
way down; :func:`thaw` gives plain dicts and lists back (for json.dumps, which takes no mapping
proxies).
"""

import types
from collections.abc import Mapping

import numpy as np


def freeze(obj):
    """A deep read-only copy of ``obj`` (dict, list, tuple, set, ndarray; other objects as they are)."""
    if isinstance(obj, Mapping):
        return types.MappingProxyType({k: freeze(v) for k, v in obj.items()})
    if isinstance(obj, (list, tuple)):
        return tuple(freeze(v) for v in obj)
    if isinstance(obj, (set, frozenset)):
        return frozenset(freeze(v) for v in obj)
    if isinstance(obj, np.ndarray):
        return read_only(obj)
    return obj


def read_only(array):
    """``array`` itself if it is already read-only, else a read-only copy (the caller's stays writable)."""
    if not array.flags.writeable:
        return array
    copy = np.array(array)
    copy.flags.writeable = False
    return copy


def thaw(obj):
    """Plain dicts and lists of a :func:`freeze` result (or of any nesting of mappings and tuples)."""
    if isinstance(obj, Mapping):
        return {k: thaw(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [thaw(v) for v in obj]
    return obj
