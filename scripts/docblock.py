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

"""The generated blocks of the docs: one written between its markers (atomically), one read."""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from crimp_twin.files import atomic_write  # noqa: E402, I100


def replace_block(text, begin, end, lines, where='the doc'):
    """Return ``text`` with ``lines`` between the lines ``begin`` and ``end`` (ValueError)."""
    head, found, rest = text.partition(begin)
    _, found_end, tail = rest.partition(end)
    if not (found and found_end):
        raise ValueError('%s has no generated block (%s)' % (where, begin))
    return head + '\n'.join([begin] + lines + [end]) + tail


def write_blocks(doc_md, blocks):
    """Write each ``(begin, end, lines)`` of ``blocks`` into ``doc_md``, whole or not at all."""
    with open(doc_md, encoding='utf-8') as fh:
        text = fh.read()
    for begin, end, lines in blocks:
        text = replace_block(text, begin, end, lines, doc_md)
    with atomic_write(doc_md) as fh:
        fh.write(text)


def read_block(doc_md, begin, end):
    """Return the lines of ``doc_md``'s block ``begin`` ... ``end``, blank edges stripped."""
    with open(doc_md, encoding='utf-8') as fh:
        text = fh.read()
    return text.split(begin)[1].split(end)[0].strip('\n').splitlines()


def write_json(path, figs):
    """Write ``figs`` to ``path`` as the studies keep them (indent 1, keys sorted)."""
    with atomic_write(path) as fh:
        fh.write(json.dumps(figs, indent=1, sort_keys=True) + '\n')


def write_study_doc(figs, lines, *, doc_json, doc_md, begin, end):
    """
    Write ``figs`` to ``doc_json`` and ``lines`` between ``begin`` and ``end`` of ``doc_md``.

    Each file is written whole or not at all (``atomic_write``): an interrupted study never
    leaves a doc or a JSON that looks complete.
    """
    write_json(doc_json, figs)
    write_blocks(doc_md, [(begin, end, [''] + lines + [''])])
