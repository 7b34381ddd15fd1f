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

"""The rosbag2 storages the bags are written and read in: their ids and file suffixes."""

# rosbag2's storage_identifier -> the suffix of its storage files
EXTENSIONS = {'mcap': '.mcap', 'sqlite3': '.db3'}
STORAGES = tuple(EXTENSIONS)
# what the node records in and `crimp --bag` writes unless told (rosbag2's default since Iron)
DEFAULT_STORAGE = 'mcap'
# a recording in progress (or interrupted) is the folder DIR.partial until it is closed
PARTIAL_SUFFIX = '.partial'


def storage_of_file(name):
    """Return the storage id of a storage file's name ('x.mcap': 'mcap'), or None."""
    return next((s for s, ext in EXTENSIONS.items() if name.endswith(ext)), None)
