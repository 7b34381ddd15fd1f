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

"""Packaging of crimp_twin: ament_python for colcon, and pip (the `crimp-twin` command)."""

from glob import glob
import os
import subprocess
import sys

from setuptools import find_packages
from setuptools import setup
from setuptools.command.install import install

package_name = 'crimp_twin'

# What the model and the offline tools import (package.xml names the same as rosdep keys).
# rclpy and the message packages come from ROS (package.xml, requirements-ros.txt), not pip.
INSTALL_REQUIRES = [
    'numpy>=1.26',
    'numba>=0.60',
    'pyyaml>=6.0',
    'matplotlib>=3.8',
    # the bag layer: rosbags (type stores, sqlite3 writer) and the official MCAP library,
    # bounded to the versions it is tested with (see crimp_twin/bag/writer.py), and the
    # MCAP chunk compressions (bag/mcapio.py; mcap requires both, unbounded): below the
    # next release that may break the API (a 0.x minor, a major)
    'rosbags>=0.10,<0.12',
    'mcap>=1.6,<2',
    'zstandard>=0.21,<0.27',
    'lz4>=4.0,<5',
    'scipy>=1.11',
]
# sweep and optimize on several cores or a cluster (--jobs N, --scheduler); `--jobs 1`
# needs neither.  No rosdep key exists for them: `pip install crimp_twin[dask]`.
DASK_EXTRA = ['dask>=2024.1', 'distributed>=2024.1']

# One command on a pip user's PATH; `python -m crimp_twin VERB` is the same.
CONSOLE_SCRIPTS = ['crimp-twin = crimp_twin.__main__:main']
# colcon (ament_python) runs `setup.py ... install` or `develop`, which put the scripts in
# lib/crimp_twin (setup.cfg), where `ros2 run crimp_twin VERB` finds them: only there do the
# generic names belong. pip builds a wheel, whose scripts would land on PATH.
ROS_EXECUTABLES = [
    'sim = crimp_twin.cli.sim:main',
    'sim_managed = crimp_twin.cli.sim_managed:main',
    'crimp = crimp_twin.cli.crimp:main',
    'sweep = crimp_twin.cli.sweep:main',
    'charge = crimp_twin.cli.charge:main',
    'optimize = crimp_twin.cli.optimize:main',
    'rig = crimp_twin.cli.rig:main',
    'paper = crimp_twin.cli.paper:main',
    'operator = crimp_twin.cli.operator:main',
    'validate = crimp_twin.cli.validate:main',
    'recover = crimp_twin.cli.recover:main',
    'calibrate = crimp_twin.cli.calibrate:main',
    'compile = crimp_twin.cli.compile:main',
    'monitor = crimp_twin.cli.monitor:main',
    'layout = crimp_twin.cli.layout:main',
]
if {'install', 'develop'} & set(sys.argv[1:]):
    CONSOLE_SCRIPTS += ROS_EXECUTABLES


class InstallAndCompile(install):
    """
    ``setup.py install`` (what colcon runs), then the numba warm-up in the install tree.

    The kernels compile once here, into the installed package's __pycache__, so that no
    user's first ``crimp`` or ``sim`` compiles (``crimp-twin compile``; ``make bench``
    measures its cost, first_start in bench/results.json).  Skipped under a staging root
    (a wheel, a distribution package: their paths are not the final ones, and numba keys
    its cache by path; the first run then compiles) and with CRIMP_TWIN_COMPILE=0.  A
    failure is a warning, not a failed build.
    """

    def run(self):
        super().run()
        if self.root or os.environ.get('CRIMP_TWIN_COMPILE', '1') == '0':
            return
        env = dict(os.environ)
        env.pop('NUMBA_CACHE_DIR', None)  # into the install tree, where every user finds it
        env.pop('NUMBA_DISABLE_JIT', None)
        env['PYTHONPATH'] = os.pathsep.join(
            p for p in (self.install_lib, env.get('PYTHONPATH')) if p)
        print('crimp_twin: compiling the model kernels into %s' % self.install_lib, flush=True)
        done = subprocess.run([sys.executable, '-m', 'crimp_twin', 'compile'],
                              cwd=self.install_lib, env=env, stderr=subprocess.STDOUT)
        if done.returncode:
            print('crimp_twin: warning: the build-time compile failed (exit status %d); the '
                  'first run compiles instead' % done.returncode, file=sys.stderr)


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages',
            ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'), glob('config/*.yaml')),
        (os.path.join('share', package_name, 'launch'), glob('launch/*.launch.py')),
        (os.path.join('share', package_name, 'urdf'), glob('urdf/*.urdf')),
        (os.path.join('share', package_name, 'layouts'), glob('layouts/*')),
        # the synthetic reference recording: an example for `validate` (README)
        (os.path.join('share', package_name, 'bags', 'reference_750mcm'),
            glob('test/data/reference_750mcm/*')),
    ],
    install_requires=INSTALL_REQUIRES,
    zip_safe=True,
    maintainer='crimp_twin maintainers',
    maintainer_email='crimp-twin@example.com',
    description='Digital twin of a battery electrohydraulic crimping tool.',
    license='Apache-2.0',
    tests_require=['pytest'],
    extras_require={
        'dask': DASK_EXTRA,
        'test': [
            'pytest',
            'mcap-ros2-support>=0.5,<0.7',
        ],
    },
    entry_points={
        'console_scripts': CONSOLE_SCRIPTS,
    },
    cmdclass={'install': InstallAndCompile},
)
