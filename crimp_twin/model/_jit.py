# Copyright 2026 crimp_twin contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Numba decorator with an on-disk cache that degrades gracefully.

Compiled functions are cached in the package's __pycache__ or, when that folder is
read-only, in a per-user cache folder, in a sub-folder keyed by the source hash.  When
no folder can be written the functions are compiled in memory on every start: an
unwritable cache is not an error.
Setting ``NUMBA_DISABLE_JIT=1`` runs every kernel as plain Python (the reference path).
"""

import hashlib
import os
import re
import shutil
import tempfile

import numba

# Written into every cache folder this module makes: the pruner removes only folders that
# hold it, never a user's folder that happens to be named crimp_twin-* (issue 11).
MARKER = 'CRIMP_TWIN_NUMBA_CACHE'
_TAG = re.compile(r'crimp_twin-[0-9a-f]{16}$')


def _source_hash():
    """
    Hash every model source file.

    numba's cache only checks a function's own file, so a change in a called kernel
    elsewhere would reuse stale machine code.  Keying the cache folder by this hash
    makes any source change a fresh cache.
    """
    here = os.path.dirname(os.path.abspath(__file__))
    digest = hashlib.sha1()
    for name in sorted(os.listdir(here)):
        if name.endswith('.py'):
            with open(os.path.join(here, name), 'rb') as fh:
                digest.update(name.encode() + b'\0' + fh.read())
    return digest.hexdigest()[:16]


def _writable(folder):
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def _cache_folder():
    """Choose a writable numba cache folder keyed by the source hash, or None."""
    tag = 'crimp_twin-' + _source_hash()
    here = os.path.dirname(os.path.abspath(__file__))
    user = os.environ.get('NUMBA_CACHE_DIR')
    if user:
        candidates = [os.path.join(user, tag)]
    else:
        candidates = [os.path.join(here, '__pycache__', tag),
                      os.path.join(os.path.expanduser('~'), '.cache', 'crimp_twin', tag),
                      os.path.join(tempfile.gettempdir(), 'crimp_twin_numba_%d' % os.getuid(),
                                   tag)]
    for target in candidates:
        if _writable(target) and _mark(target):
            _prune_stale(target)
            return target
    return None


def _mark(folder):
    """Mark ``folder`` as made by this module (idempotent); False if it cannot be."""
    path = os.path.join(folder, MARKER)
    if os.path.isfile(path):
        return True
    try:
        with open(path, 'w', encoding='utf-8') as fh:
            fh.write('numba cache of crimp_twin; removed when the model sources change\n')
    except OSError:
        return False
    return True


def _prune_stale(target):
    """Remove this module's cache folders of older sources beside ``target`` (best effort)."""
    parent = os.path.dirname(target)
    try:
        names = os.listdir(parent)
    except OSError:
        return
    for name in names:
        path = os.path.join(parent, name)
        if (_TAG.match(name) and path != target and not os.path.islink(path)
                and os.path.isfile(os.path.join(path, MARKER))):
            shutil.rmtree(path, ignore_errors=True)


_FOLDER = _cache_folder()
_CACHE = _FOLDER is not None
if _CACHE:
    numba.config.CACHE_DIR = _FOLDER

DISABLED = bool(int(os.environ.get('NUMBA_DISABLE_JIT', '0') or '0'))


def kernel(fn):
    """Compile ``fn`` in nopython mode, cached on disk when possible."""
    return numba.njit(cache=_CACHE, nogil=True, error_model='numpy')(fn)
