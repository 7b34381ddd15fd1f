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

"""crimp_twin uses other libraries through their public API: no private name, no patching."""

import ast
import os

import pytest

PACKAGE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                       'crimp_twin')
# Known uses outside the bag layer, for their owners to remove (then this test asks for the
# entry to go).
KNOWN = set()
# Known uses of a public but undocumented attribute of another library: (file, the code,
# the library object that lacks a public way, the names such a way would have).  rosbags'
# Writer commits a sqlite3 recording only on close; the recorder's periodic flush commits
# through the writer's storage connection (rosbags 0.10 to 0.11, as pinned; test_recover
# proves a flushed sqlite3 recording survives a kill).  docs/bags.md says so.
UNDOCUMENTED = {('bag/writer.py', 'self.writer.storage.conn.commit()',
                 'rosbags.rosbag2:Writer', ('flush', 'commit', 'sync'))}


def sources():
    for folder, _, names in os.walk(PACKAGE):
        for name in sorted(names):
            if name.endswith('.py'):
                path = os.path.join(folder, name)
                with open(path, encoding='utf-8') as fh:
                    yield os.path.relpath(path, PACKAGE), ast.parse(fh.read(), path)


def private(name):
    return name.startswith('_') and not (name.startswith('__') and name.endswith('__'))


def foreign_names(tree):
    """Names a module binds by importing another library (not crimp_twin itself)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if not a.name.startswith('crimp_twin'):
                    names.add((a.asname or a.name).split('.')[0])
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0 and not (node.module or '').startswith('crimp_twin'):
                for a in node.names:
                    names.add(a.asname or a.name)
                    if private(a.name):
                        names.add('<private import %s.%s>' % (node.module, a.name))
    return names


def own_private_names():
    """Every _name crimp_twin defines itself (functions, classes, attributes, variables)."""
    names = set()
    for _, tree in sources():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
            elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
                names.add(node.attr)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                names.add(node.id)
            elif isinstance(node, ast.arg):
                names.add(node.arg)
    return {n for n in names if private(n)}


def root(node):
    while isinstance(node, (ast.Attribute, ast.Call, ast.Subscript)):
        node = node.func if isinstance(node, ast.Call) else node.value
    return node.id if isinstance(node, ast.Name) else None


def test_no_private_attribute_of_another_library():
    own = own_private_names()
    found, known = [], set()
    for rel, tree in sources():
        foreign = foreign_names(tree)
        found += ['%s: imports %s' % (rel, n[1:-1]) for n in foreign if n.startswith('<')]
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and private(node.attr):
                if root(node) in foreign or node.attr not in own:
                    entry = (rel.split('/')[0] + '/', ast.unparse(node))
                    if entry in KNOWN:
                        known.add(entry)
                        continue
                    found.append('%s:%d: %s' % (rel, node.lineno, ast.unparse(node)))
    assert found == []
    assert known == KNOWN  # a use that went away: drop it from KNOWN


def test_no_method_of_another_library_is_replaced():
    """No function or lambda assigned over an attribute of an imported or passed-in object."""
    found = []
    for rel, tree in sources():
        foreign = foreign_names(tree)
        module_defs = {n.name for n in tree.body
                       if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}
        scopes = [(tree, module_defs)] + [
            (f, {n.name for n in ast.walk(f) if n is not f
                 and isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))})
            for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))]
        for scope, defs in scopes:
            for node in ast.walk(scope):
                if isinstance(node, ast.Assign):
                    value = node.value
                    is_function = isinstance(value, ast.Lambda) or (
                        isinstance(value, ast.Name) and value.id in defs)
                    for target in node.targets:
                        if (isinstance(target, ast.Attribute) and is_function
                                and (root(target) in foreign or scope is not tree)
                                and root(target) not in ('self', 'cls')):
                            found.append('%s:%d: %s = %s' % (
                                rel, node.lineno, ast.unparse(target), ast.unparse(value)))
                elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                      and node.func.id == 'setattr' and node.args
                      and root(node.args[0]) in foreign):
                    found.append('%s:%d: %s' % (rel, node.lineno, ast.unparse(node)))
    assert sorted(set(found)) == []


@pytest.mark.parametrize('needle', ['write_string', 'write_channel', 'close_chunk', '.bio',
                                    'storage_mcap', 'add_type_hashes'])
def test_the_rosbags_internals_of_issue_18_are_gone(needle):
    hits = []
    for folder, _, names in os.walk(PACKAGE):
        for name in names:
            if name.endswith('.py'):
                with open(os.path.join(folder, name), encoding='utf-8') as fh:
                    if needle in fh.read():
                        hits.append(name)
    assert hits == []


@pytest.mark.parametrize('rel, code, owner, names', sorted(UNDOCUMENTED))
def test_undocumented_uses_are_still_needed(rel, code, owner, names):
    """Each use is still in its file, and the library still offers no public way."""
    import importlib
    with open(os.path.join(PACKAGE, rel), encoding='utf-8') as fh:
        assert code in fh.read(), 'gone from %s: drop it from UNDOCUMENTED' % rel
    module, _, name = owner.partition(':')
    offered = [n for n in names if hasattr(getattr(importlib.import_module(module), name), n)]
    assert offered == [], '%s now has %s: use it instead of %s' % (owner, offered, code)
