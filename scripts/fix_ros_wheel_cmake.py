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
Point the CMake files of the ROS 2 wheels in a venv at that venv's Python and numpy headers.

    python scripts/fix_ros_wheel_cmake.py [VENV]     # default: the venv of this interpreter

The PyPI ROS 2 wheels export CMake targets (``share/*/cmake/*__rosidl_generator_pyExport.cmake``)
whose include folders are those of the machine that built them
(``/opt/python/cp311-cp311/...``); CMake refuses a target with a missing include folder, so an
interface package (``crimp_twin_interfaces``) cannot be built against them as they are.  This
rewrites those two folders to the venv's own, in place, each file atomically (a temporary file
renamed over it); a file already pointing elsewhere is left as it is, so a second run changes
nothing.  A ROS 2 install from the distribution needs none of this.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile

# include folders as the manylinux build machine names them
BUILD_PYTHON_INCLUDE = re.compile(r'/opt/python/cp3\d+-cp3\d+/include/python3\.\d+')
BUILD_NUMPY_INCLUDE = re.compile(
    r'/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/(?:_core|core)/include')
QUERY = ('import sysconfig, numpy; print(sysconfig.get_paths()["include"]); '
         'print(numpy.get_include())')


def venv_includes(venv):
    """Return (Python include folder, numpy include folder) of the venv's interpreter."""
    python = os.path.join(venv, 'bin', 'python')
    done = subprocess.run([python, '-c', QUERY], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit('fix_ros_wheel_cmake: %s cannot report its include folders: %s'
                         % (python, done.stderr.strip().splitlines()[-1:] or '?'))
    python_inc, numpy_inc = done.stdout.split()
    return python_inc, numpy_inc


def rewrite(path, python_inc, numpy_inc):
    """Rewrite one file; return True if it changed."""
    with open(path, 'r', encoding='utf-8') as fh:
        text = fh.read()
    # numpy first: its folder also holds the build machine's prefix
    new = BUILD_NUMPY_INCLUDE.sub(numpy_inc.replace('\\', '/'), text)
    new = BUILD_PYTHON_INCLUDE.sub(python_inc.replace('\\', '/'), new)
    if new == text:
        return False
    folder = os.path.dirname(path)
    fd, tmp = tempfile.mkstemp(prefix='.fix-', dir=folder)
    try:
        with os.fdopen(fd, 'w', encoding='utf-8') as fh:
            fh.write(new)
        os.chmod(tmp, os.stat(path).st_mode & 0o7777)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return True


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('venv', nargs='?', default=sys.prefix,
                        help='the venv holding the ROS 2 wheels (default: %(default)s)')
    args = parser.parse_args(argv)
    share = os.path.join(args.venv, 'share')
    if not os.path.isdir(share):
        print('fix_ros_wheel_cmake: no %s: not a venv of the ROS 2 wheels' % share,
              file=sys.stderr)
        return 2
    python_inc, numpy_inc = venv_includes(args.venv)
    changed = 0
    for folder, _, files in os.walk(share):
        for name in files:
            if name.endswith('.cmake') and rewrite(os.path.join(folder, name), python_inc,
                                                   numpy_inc):
                changed += 1
    print('fix_ros_wheel_cmake: %d CMake file(s) of %s now name %s and %s'
          % (changed, share, python_inc, numpy_inc))
    return 0


if __name__ == '__main__':
    sys.exit(main())
