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
import re

import pytest

PACKAGE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                       'crimp_twin')
# Known uses outside the bag layer (the test asks for an entry to go when its use does), each
# with its reason.  node/managed.py: rclpy's LifecycleNode offers no request queue deeper
# than rcl_lifecycle's 10 for its services, so the node creates them itself around rclpy's
# own handlers, reachable only by their name-mangled names (docs/node.md says so).
KNOWN = {('node/', "'_LifecycleNodeMixin__on_'")}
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
    """
    Return every _name crimp_twin defines itself: (all of them, those on its own objects).

    All: functions, classes, attributes, variables, arguments.  On its own objects (what
    ``self._name`` and ``cls._name`` may mean): methods and class-body names of its
    classes and the attributes it assigns; a module's function ``_parameters`` does not
    make ``self._parameters`` (rclpy's) its own.
    """
    names, on_objects = set(), set()
    for _, tree in sources():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
            elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
                names.add(node.attr)
                on_objects.add(node.attr)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                names.add(node.id)
            elif isinstance(node, ast.arg):
                names.add(node.arg)
            if isinstance(node, ast.ClassDef):
                for item in node.body:
                    if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                        on_objects.add(item.name)
                    elif isinstance(item, (ast.Assign, ast.AnnAssign)):
                        targets = item.targets if isinstance(item, ast.Assign) else [item.target]
                        on_objects.update(n.id for target in targets for n in ast.walk(target)
                                          if isinstance(n, ast.Name))
    return ({n for n in names if private(n)}, {n for n in on_objects if private(n)})


def mangled(text):
    """Return True for a name-mangled private name, ``_Class__attr`` (or its prefix)."""
    return re.match(r'_[A-Za-z]\w*?__\w*$', text) is not None


def root(node):
    while isinstance(node, (ast.Attribute, ast.Call, ast.Subscript)):
        node = node.func if isinstance(node, ast.Call) else node.value
    return node.id if isinstance(node, ast.Name) else None


def private_uses(tree, own, on_objects):
    """Yield the code (node) in ``tree`` that names another library's private attribute."""
    foreign = foreign_names(tree)
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and private(node.attr):
            mine = on_objects if root(node) in ('self', 'cls') else own
            if root(node) in foreign or node.attr not in mine:
                yield node
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id in ('getattr', 'hasattr', 'setattr', 'delattr')
              and len(node.args) > 1 and isinstance(node.args[1], ast.Constant)
              and isinstance(node.args[1].value, str) and private(node.args[1].value)):
            mine = on_objects if root(node.args[0]) in ('self', 'cls') else own
            if root(node.args[0]) in foreign or node.args[1].value not in mine:
                yield node
        elif (isinstance(node, ast.Constant) and isinstance(node.value, str)
              and mangled(node.value)):
            yield node  # a class's private by its mangled name, however it is looked up


def test_no_private_attribute_of_another_library():
    own, on_objects = own_private_names()
    found, known = [], set()
    for rel, tree in sources():
        foreign = foreign_names(tree)
        found += ['%s: imports %s' % (rel, n[1:-1]) for n in foreign if n.startswith('<')]
        for node in private_uses(tree, own, on_objects):
            entry = (rel.split('/')[0] + '/', ast.unparse(node))
            if entry in KNOWN:
                known.add(entry)
                continue
            found.append('%s:%d: %s' % (rel, node.lineno, ast.unparse(node)))
    assert found == []
    assert known == KNOWN  # a use that went away: drop it from KNOWN


@pytest.mark.parametrize('code', [
    'self._parameter_overrides.get(name)', 'sorted(self._parameters)',
    'self._descriptors[name]', "getattr(self, '_parameters', {})",
    "getattr(self, '_LifecycleNodeMixin__on_change_state')"])
def test_the_scan_catches_rclpy_privates_on_a_node(code):
    """A private of rclpy's Node reached through ``self`` of a crimp_twin node is found."""
    tree = ast.parse('from rclpy.node import Node\n\n\nclass Twin(Node):\n'
                     '    def f(self, name):\n        return %s\n' % code)
    own, on_objects = own_private_names()
    assert [ast.unparse(n) for n in private_uses(tree, own, on_objects)] != []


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
