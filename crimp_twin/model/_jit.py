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
read-only, in a per-user cache folder, in a sub-folder keyed by the source hash.  A
read-only package folder that holds a cache made at build time (``crimp_twin.warmup``)
seeds the per-user folder with a copy.  When no folder can be written the functions are
compiled in memory on every start: an unwritable cache is not an error.
``NUMBA_CACHE_DIR`` names the cache's parent folder instead.
Setting ``NUMBA_DISABLE_JIT=1`` runs every kernel as plain Python (the reference path).

A stamp file in the cache folder lists the machines (numba version, Python, CPU) the
cache was filled for; ``cache_status`` compares it with this process.  The stamp is a
hint for a message and the build-time warm-up: numba's own index decides what it loads.
"""

import hashlib
import json
import os
import re
import shutil
import sys
import tempfile

import numba
from numba.core.registry import cpu_target

# Written into every cache folder this module makes: the pruner removes only folders that
# hold it, never a user's folder that happens to be named crimp_twin-* (issue 11).
MARKER = 'CRIMP_TWIN_NUMBA_CACHE'
_TAG = re.compile(r'crimp_twin-[0-9a-f]{16}$')
# The stamp file in the cache folder: the machines its kernels were compiled for.
STAMP = 'compiled.json'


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
    in_tree = os.path.join(here, '__pycache__', tag)
    user = os.environ.get('NUMBA_CACHE_DIR')
    if user:
        candidates = [os.path.join(user, tag)]
    else:
        candidates = [in_tree,
                      os.path.join(os.path.expanduser('~'), '.cache', 'crimp_twin', tag),
                      os.path.join(tempfile.gettempdir(), 'crimp_twin_numba_%d' % os.getuid(),
                                   tag)]
    for target in candidates:
        if _writable(target) and _mark(target):
            if target != in_tree:
                _seed(target, in_tree)
            _prune_stale(target)
            return target
    return None


def _seed(target, source):
    """
    Copy the build-time cache of a read-only install into ``target`` (best effort).

    numba writes where it reads, so it cannot use a cache in a folder it cannot write;
    numba 0.58 and newer key an entry by the hash of its source file and by the absolute
    folder of that file (not of the cache), so the copied entries stay valid.
    """
    if os.path.isfile(os.path.join(target, STAMP)) or not os.path.isfile(
            os.path.join(source, STAMP)):
        return
    try:
        shutil.copytree(source, target, dirs_exist_ok=True)
    except (OSError, shutil.Error):
        pass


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

# Every dispatcher made by ``kernel``, for ``compile_counts``.
KERNELS = []


def kernel(fn):
    """Compile ``fn`` in nopython mode, cached on disk when possible."""
    dispatcher = numba.njit(cache=_CACHE, nogil=True, error_model='numpy')(fn)
    KERNELS.append(dispatcher)
    return dispatcher


def cache_folder():
    """Return the numba cache folder in use, or None (no writable folder: memory only)."""
    return _FOLDER


def compile_counts():
    """
    Return (loaded, compiled): kernel signatures this process took from the cache or compiled.

    numba counts each signature it compiles as a cache miss, cached on disk or not; a
    kernel called only from other kernels is counted when its caller is compiled.
    """
    loaded = compiled = 0
    for dispatcher in KERNELS:
        stats = getattr(dispatcher, 'stats', None)  # None: NUMBA_DISABLE_JIT
        if stats is not None:
            loaded += sum(stats.cache_hits.values())
            compiled += sum(stats.cache_misses.values())
    return loaded, compiled


def fingerprint():
    """Return what a cached kernel must match: numba, Python, target CPU and the sources."""
    triple, cpu, features = cpu_target.target_context.codegen().magic_tuple()
    return {'numba': numba.__version__,
            'python': '%d.%d%s' % (sys.version_info[0], sys.version_info[1],
                                   getattr(sys, 'abiflags', '')),
            'target': triple, 'cpu': cpu, 'cpu_features': features,
            'sources': _source_hash()}


def _read_stamp():
    try:
        with open(os.path.join(_FOLDER, STAMP), 'r', encoding='utf-8') as fh:
            machines = json.load(fh).get('machines', [])
    except (OSError, ValueError, AttributeError):
        return []
    return [m for m in machines if isinstance(m, dict)] if isinstance(machines, list) else []


# Read in this order when saying why a cache does not fit.
_WHAT = (('numba', 'numba'), ('python', 'Python'), ('target', 'target'), ('cpu', 'CPU'),
         ('cpu_features', 'CPU features'))


def cache_status():
    """
    Return (fits, why): whether the cache holds compiled kernels for this machine.

    ``why`` is one line for the user when it does not: no cache folder, nothing compiled
    yet, or compiled for another numba, Python or CPU (then they compile once, here).
    """
    if DISABLED:
        return True, 'NUMBA_DISABLE_JIT is set: the kernels run as plain Python'
    if _FOLDER is None:
        return False, ('no writable cache folder (package folder, ~/.cache, %s): the kernels '
                       'compile in memory at every start; set NUMBA_CACHE_DIR'
                       % tempfile.gettempdir())
    machines = _read_stamp()
    here = fingerprint()
    if here in machines:
        return True, 'compiled kernels in %s' % _FOLDER
    if not machines:
        return False, 'no compiled kernels in %s yet' % _FOLDER
    last = machines[-1]
    for key, word in _WHAT:
        if last.get(key) != here[key]:
            if key == 'cpu_features':
                return False, ('the kernels in %s were compiled for other CPU features'
                               % _FOLDER)
            return False, ('the kernels in %s were compiled for %s %s, this is %s'
                           % (_FOLDER, word, last.get(key), here[key]))
    return False, 'the kernels in %s were compiled for other sources' % _FOLDER


def mark_compiled():
    """Add this machine to the cache folder's stamp (atomically; best effort)."""
    if DISABLED or _FOLDER is None:
        return False
    here = fingerprint()
    machines = [m for m in _read_stamp() if m != here] + [here]
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix='.' + STAMP, dir=_FOLDER)
        with os.fdopen(fd, 'w', encoding='utf-8') as fh:
            json.dump({'machines': machines[-8:]}, fh, indent=1, sort_keys=True)
        os.replace(tmp, os.path.join(_FOLDER, STAMP))
    except OSError:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        return False
    return True
