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
The bounds on every YAML document the package reads: parameter files and what a bag holds.

Small and free of the model, so that the bag tools share it without importing the model.
"""

import yaml

# Bounds on what a parameter file may cost to read: the packaged files are ~10 KB, a few
# levels deep and use no anchors.  An alias-free document costs memory in proportion to
# its size, so these three bounds make every read fast and small (issue 11: a 10 KB alias
# bomb took 114 s and 5 GB; issue 29: one in a bag's custom_data took validate 26 s, 1.9 GB).
MAX_YAML_BYTES = 1 << 20
MAX_YAML_DEPTH = 32
# Longest rendering of a value in an error message [characters].
MAX_MESSAGE_VALUE = 200


class BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses aliases and nesting deeper than MAX_YAML_DEPTH."""

    WHAT = 'parameter files'  # (what the refusal of an alias names)

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None, None, 'aliases (*%s) are not accepted in %s'
                % (clip(event.anchor, 40), self.WHAT), event.start_mark)
        self._depth = getattr(self, '_depth', 0) + 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, 'nested deeper than %d levels' % MAX_YAML_DEPTH,
                    self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def clip(text, limit=MAX_MESSAGE_VALUE):
    """Return ``text`` (any object: its str) on one line, at most ``limit`` characters."""
    text = ' '.join(str(text).split())
    return text if len(text) <= limit else text[:limit - 5] + ' ...'


def problem(exc):
    """Return (' line N' or '', the problem) of a YAMLError, for a one-line message."""
    mark = getattr(exc, 'problem_mark', None)
    where = ' line %d' % (mark.line + 1) if mark is not None else ''
    return where, clip(getattr(exc, 'problem', None) or exc)


def safe_load(text, loader=BoundedLoader):
    """Parse YAML text with the bounds (no aliases, limited depth); yaml.YAMLError if not."""
    return yaml.load(text, Loader=loader)  # noqa: S506  (a SafeLoader subclass)
