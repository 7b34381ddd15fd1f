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

"""A study's figures written as its JSON and as the generated block of its doc (atomically)."""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from crimp_twin.files import atomic_write  # noqa: E402, I100


def write_study_doc(figs, lines, *, doc_json, doc_md, begin, end):
    """
    Write ``figs`` to ``doc_json`` and ``lines`` between ``begin`` and ``end`` of ``doc_md``.

    Each file is written whole or not at all (``atomic_write``): an interrupted study never
    leaves a doc or a JSON that looks complete.
    """
    with atomic_write(doc_json) as fh:
        fh.write(json.dumps(figs, indent=1, sort_keys=True) + '\n')
    with open(doc_md, encoding='utf-8') as fh:
        text = fh.read()
    head, found, rest = text.partition(begin)
    if not found:
        raise ValueError('%s has no generated block (%s)' % (doc_md, begin))
    _, _, tail = rest.partition(end)
    with atomic_write(doc_md) as fh:
        fh.write(head + '\n'.join([begin, ''] + lines + ['', end]) + tail)
