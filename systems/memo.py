"""A content-keyed cache for pure functions of arrays: a point solve asks for the same modes of
the same matrices several times (the condensed residuals at N_h and at the refinement, the
Craig-Bampton models of their time checks and of the monodromy), and a backbone's points ask
again. Only what does not depend on omega is cached (a backbone's points share nothing else);
:func:`cache_clear` empties every cache, as a first point on a new structure finds them."""
from __future__ import annotations

import hashlib
from collections import OrderedDict
from functools import wraps

import numpy as np

# entries kept per function (the most recently used)
SIZE = 16
# every memoized function's cache_clear
_CLEARS = []
# An array of more bytes is keyed by a digest of them, not a copy: a structure's matrices are keys
# of several caches (3000 DOFs: 72 MB each), and hashing them is nothing to what they key
DIGEST_ABOVE = 1 << 16


def _key(a):
    if isinstance(a, np.ndarray):
        if a.nbytes > DIGEST_ABOVE:
            return (a.dtype.str, a.shape, hashlib.blake2b(np.ascontiguousarray(a), digest_size=32).digest())
        return (a.dtype.str, a.shape, a.tobytes())
    return a


def _frozen(v):
    if isinstance(v, np.ndarray):
        v = v.view()
        v.flags.writeable = False
        return v
    if isinstance(v, tuple):
        return tuple(_frozen(x) for x in v)
    return v


def by_content(fn):
    """``fn`` memoized on the bytes, dtype and shape of its array arguments (other arguments by
    value); the cached arrays are returned read-only, so a caller cannot change them."""
    cache: OrderedDict = OrderedDict()

    @wraps(fn)
    def cached(*args):
        key = tuple(_key(np.ascontiguousarray(a) if isinstance(a, np.ndarray) else a) for a in args)
        if key in cache:
            cache.move_to_end(key)
            return cache[key]
        value = _frozen(fn(*args))
        cache[key] = value
        if len(cache) > SIZE:
            cache.popitem(last=False)
        return value

    cached.cache_clear = cache.clear
    _CLEARS.append(cache.clear)
    return cached


def cache_clear() -> None:
    """Empty the cache of every function memoized by :func:`by_content`."""
    for clear in _CLEARS:
        clear()
