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

"""The files the tools write: output paths checked before any work, written atomically."""

import contextlib
import os
import sys
import tempfile


class UsageError(Exception):
    """A user's mistake: reported as one line, exit status 2."""


def check_output(path, option=None):
    """
    Refuse an output path before any work: return it if a regular file can go there.

    '-' (standard output) and a new file in an existing, writable folder are fine; an
    existing target must be a regular file (it is replaced, keeping its mode).  A
    directory, a symlink, a FIFO or a device is refused rather than replaced.
    """
    if path is None or path == '-':
        return path
    what = '%s %s' % (option, path) if option else path
    if os.path.islink(path):
        raise UsageError('%s: is a symbolic link, not replaced (give the file it names)' % what)
    if os.path.isdir(path):
        raise UsageError('%s: is a folder, expected a file name' % what)
    if os.path.exists(path) and not os.path.isfile(path):
        raise UsageError('%s: not a regular file (a FIFO or device?), not replaced' % what)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UsageError('%s: folder %s does not exist' % (what, folder))
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError('%s: folder %s is not writable' % (what, folder))
    return path


@contextlib.contextmanager
def atomic_write(path, mode='w'):
    """
    Open a temporary file beside ``path`` and rename it into place on success.

    A failure or interruption leaves no half-written file under the final name.  The file
    gets the mode of the one it replaces (else the umask's default for a new file).
    ``path`` '-' writes to standard output.
    """
    if path == '-':
        yield sys.stdout
        sys.stdout.flush()
        return
    check_output(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix='.' + os.path.basename(path) + '.', suffix='.part',
                               dir=folder)
    try:
        if os.path.isfile(path):
            file_mode = os.stat(path).st_mode & 0o7777
        else:
            umask = os.umask(0)
            os.umask(umask)
            file_mode = 0o666 & ~umask
        os.chmod(tmp, file_mode)
        with os.fdopen(fd, mode, encoding=None if 'b' in mode else 'utf-8') as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
