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
Copy the ros/rosdistro entries of this repository's dependency keys into test/data.

rosdep resolves a key either by a rule of rosdep/*.yaml (system and pip packages) or as a
ROS package released in the distribution file of a ROS distribution.  This script reads a
checkout of ros/rosdistro (``git clone`` of the repository) and writes, for every key of
every package.xml here plus the keys given with ``--key``, the rule or the releasing
repository, with the commit they came from, to test/data/rosdep/DISTRO.yaml, which
test/test_rosdep.py checks each key against.  A key with neither is written as missing
(the test then fails and names it).

    python scripts/rosdep_snapshot.py ROSDISTRO_CHECKOUT [--distro kilted] [--key KEY ...]
"""

import argparse
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RULE_FILES = ('rosdep/base.yaml', 'rosdep/python.yaml')
DEPEND_TAGS = ('depend', 'build_depend', 'build_export_depend', 'buildtool_depend',
               'buildtool_export_depend', 'exec_depend', 'test_depend', 'doc_depend')
SKIP = {'.git', '.venv', 'build', 'install', 'log', 'out'}


def package_files(root=ROOT):
    """Return the package.xml files of this repository (not of its build or venv)."""
    found = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d not in SKIP and not d.startswith('.'))
        if 'package.xml' in files:
            found.append(os.path.join(folder, 'package.xml'))
    return found


def package_keys(path):
    """Return (name, sorted dependency keys) of one package.xml."""
    root = ET.parse(path).getroot()
    keys = {e.text.strip() for tag in DEPEND_TAGS for e in root.findall(tag) if e.text}
    return root.findtext('name').strip(), sorted(keys)


def _git(checkout, *args):
    return subprocess.run(['git', '-C', checkout] + list(args), check=True,
                          capture_output=True, text=True).stdout


def snapshot(checkout, distro, keys):
    """Return the snapshot document for ``keys`` from a rosdistro checkout at HEAD."""
    commit = _git(checkout, 'rev-parse', 'HEAD').strip()
    date = _git(checkout, 'log', '-1', '--format=%cI', 'HEAD').strip()
    rules = {}
    for name in RULE_FILES:
        doc = yaml.safe_load(_git(checkout, 'show', 'HEAD:' + name)) or {}
        for key in keys:
            if key in doc:
                rules[key] = {'file': name, 'rule': doc[key]}
    dist = yaml.safe_load(_git(checkout, 'show', 'HEAD:%s/distribution.yaml' % distro))
    released = {}
    for repo, entry in (dist.get('repositories') or {}).items():
        release = (entry or {}).get('release') or {}
        for pkg in release.get('packages') or ([repo] if release else []):
            released[pkg] = {'repository': repo, 'version': release.get('version')}
    return {
        'source': 'ros/rosdistro',
        'commit': commit,
        'date': date,
        'distribution': distro,
        'platforms': dist.get('release_platforms'),
        'rules': {k: rules[k] for k in sorted(rules)},
        'packages': {k: released[k] for k in sorted(keys) if k in released},
        'missing': sorted(k for k in keys if k not in rules and k not in released),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('checkout', help='a clone of ros/rosdistro')
    parser.add_argument('--distro', default='kilted')
    parser.add_argument('--key', action='append', default=[],
                        help='also copy this key (one a dependency is about to need)')
    args = parser.parse_args(argv)
    own = {}
    keys = set(args.key)
    for path in package_files():
        name, deps = package_keys(path)
        own[name] = os.path.relpath(path, ROOT)
        keys.update(deps)
    keys -= set(own)  # resolved from the workspace (rosdep --ignore-src)
    doc = snapshot(args.checkout, args.distro, sorted(keys))
    out = os.path.join(ROOT, 'test', 'data', 'rosdep', '%s.yaml' % args.distro)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    header = ('# The ros/rosdistro entries of the dependency keys of this repository, written '
              'by\n# scripts/rosdep_snapshot.py; test/test_rosdep.py checks every key '
              'against them.\n')
    tmp = out + '.part'
    with open(tmp, 'w', encoding='utf-8') as fh:
        fh.write(header)
        yaml.safe_dump(doc, fh, sort_keys=False, default_flow_style=False, width=99)
    os.replace(tmp, out)
    print('wrote %s: %d rules, %d released packages, %d missing %s (rosdistro %s)'
          % (os.path.relpath(out, ROOT), len(doc['rules']), len(doc['packages']),
             len(doc['missing']), doc['missing'], doc['commit'][:12]))
    return 0


if __name__ == '__main__':
    sys.exit(main())
