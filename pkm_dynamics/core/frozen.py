"""Deep read-only copies (a shared Model never changes) and their plain, JSON-ready counterparts.

:func:`freeze` turns dicts into read-only mappings (types.MappingProxyType over a private copy),
lists and tuples into tuples, sets into frozensets and NumPy arrays into read-only copies, all the
way down; :func:`thaw` gives plain dicts and lists back (for json.dumps, which takes no mapping
proxies).
"""

from collections.abc import Mapping
import types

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
    """A read-only view of ``array`` whose base is read-only too (so the flag cannot simply be set
    back); a writable ``array`` is copied first, so the caller's stays writable and unshared."""
    base = array if not array.flags.writeable else np.array(array)
    base.flags.writeable = False
    return base.view()


def thaw(obj):
    """Plain dicts and lists of a :func:`freeze` result (or of any nesting of mappings and tuples)."""
    if isinstance(obj, Mapping):
        return {k: thaw(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [thaw(v) for v in obj]
    return obj
