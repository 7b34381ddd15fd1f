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

from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

package_name = 'crimp_twin'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages',
            ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'), glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='crimp_twin maintainers',
    maintainer_email='crimp-twin@example.com',
    description='Digital twin of a battery electrohydraulic crimping tool.',
    license='Apache-2.0',
    tests_require=['pytest'],
    extras_require={
        'test': [
            'pytest',
        ],
    },
    entry_points={
        'console_scripts': [
            'sim = crimp_twin.cli.sim:main',
            'crimp = crimp_twin.cli.crimp:main',
            'sweep = crimp_twin.cli.sweep:main',
            'rig = crimp_twin.cli.rig:main',
            'operator = crimp_twin.cli.operator:main',
            'validate = crimp_twin.cli.validate:main',
            'recover = crimp_twin.cli.recover:main',
        ],
    },
)
