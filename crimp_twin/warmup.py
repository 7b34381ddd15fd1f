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
Fill numba's cache with every kernel the tools use, so that no user's start compiles.

numba compiles a kernel for the argument types of its first call; the warm-up makes
those calls on the paths the tools take (a few samples each), so the cache holds the
very signatures a later run asks for.  A colcon build runs it (setup.py, after the
install); ``crimp-twin compile`` runs it by hand; and a tool that finds no compiled
kernels for this machine (a pip install, another CPU, another numba) runs it once,
saying why, before its own work.
"""

import os
import subprocess
import sys
import threading
import time

from .config import DEFAULT_CONNECTOR, DEFAULT_PACK, load_pack, load_tool
from .model import _jit, reduced
from .model.crimp import run_crimp
from .model.params import pack
from .model.stepper import Stepper

# Model time of each warm-up run [s]: enough for every kernel to be called once.
RUN_S = 0.02


def _full_model(tool):
    """Run the full model: crimp, rig, validate, calibrate, sweep and optimize; a pack."""
    run_crimp(tool, DEFAULT_CONNECTOR, time_limit_s=RUN_S)
    # the pack in the loop (crimp --battery, the node's battery_source pack)
    run_crimp(tool, DEFAULT_CONNECTOR, time_limit_s=RUN_S, battery=load_pack(DEFAULT_PACK))


def _stepper(tool):
    """Drive the stepper as the node does: sim and sim_managed."""
    stepper = Stepper(tool, DEFAULT_CONNECTOR)
    stepper.set_input(trigger=True)
    stepper.step_until(RUN_S / 2)
    stepper.set_input(trigger=False, retract=True)
    stepper.step_until(RUN_S)
    stepper.outputs()


def _reduced_model(tool):
    """Run the reduced model: crimp, sweep and optimize with --model reduced."""
    reduced.compile_kernels(pack(tool, DEFAULT_CONNECTOR))


# (name, what it covers) in the order they run; the full model is most of the cost.
TARGETS = (('full model', _full_model), ('stepper', _stepper),
           ('reduced model', _reduced_model))


def compile_all(tool=None, progress=None):
    """
    Compile (or load) every target's kernels and stamp the cache for this machine.

    ``progress(line)`` receives one line per target.  Returns the number of kernel
    signatures compiled (0: everything came from the cache).
    """
    if tool is None:
        tool = load_tool()
    _, before = _jit.compile_counts()
    for k, (name, run) in enumerate(TARGETS, 1):
        start = time.perf_counter()
        run(tool)
        if progress is not None:
            progress('  [%d/%d] %-13s %6.1f s' % (k, len(TARGETS), name,
                                                  time.perf_counter() - start))
    _jit.mark_compiled()
    return _jit.compile_counts()[1] - before


def _announce_compile(prog, progress):
    """
    Return whether the kernels must compile now, and say why through ``progress``.

    False when the cache fits (silently) or when there is no writable cache folder (said:
    the kernels then compile in memory when first called, as numba does).
    """
    fits, why = _jit.cache_status()
    if fits:
        return False
    if _jit.cache_folder() is None:
        progress('%s: %s' % (prog, why))
        return False
    progress('%s: %s: compiling the model once for this machine (tens of seconds; '
             '`crimp-twin compile` does it ahead)' % (prog, why))
    return True


def ensure_compiled(prog, tool=None, progress=None):
    """
    Compile every kernel now if the cache holds none for this machine; else nothing.

    Says why in one line (``progress``, default standard error) before compiling; never
    raises for a cache problem: without a writable cache folder the kernels compile in
    memory when first called, as numba does.  Returns True if it compiled.
    """
    if progress is None:
        def progress(line):
            print(line, file=sys.stderr, flush=True)
    if not _announce_compile(prog, progress):
        return False
    try:
        compile_all(tool, progress)
    except Exception as exc:  # noqa: B902  (a warm-up failure must not stop the tool)
        progress('%s: the warm-up failed (%s: %s); the kernels compile when first called'
                 % (prog, type(exc).__name__, str(exc).splitlines()[0] if str(exc) else ''))
        return False
    return True


# What the child of compile_in_child runs: the warm-up, one progress line per target.
_CHILD = ('from crimp_twin import warmup\n'
          'warmup.compile_all(progress=lambda line: print(line, flush=True))\n')


def compile_in_child(prog, *, progress, alive, poll_s=0.05):
    """
    Compile as ``ensure_compiled`` does, in a child process, while ``alive()`` holds.

    For the node: its main thread only waits and relays the child's progress lines, so a
    Ctrl-C (which shuts the node's context down: ``alive()`` turns false) ends the wait
    at once, the child is terminated and no thread is left publishing into a dead
    context.  numba writes each cache file under a new name and renames it, and the stamp
    comes last (``compile_all``), so a terminated compile leaves a cache that the next
    start compiles again.  Returns True if it compiled, False if nothing was to compile
    (or a warm-up failure, said: the kernels then compile when first called), None if
    ``alive()`` turned false first.
    """
    if not _announce_compile(prog, progress):
        return False
    env = dict(os.environ)
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # this crimp_twin's
    env['PYTHONPATH'] = here + (os.pathsep + env['PYTHONPATH'] if env.get('PYTHONPATH')
                                else '')
    # a session of its own: the terminal's Ctrl-C reaches the node, which ends the child
    proc = subprocess.Popen([sys.executable, '-c', _CHILD], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    lines = []

    def relay():
        for line in proc.stdout:
            lines.append(line.rstrip('\n'))

    reader = threading.Thread(target=relay, name='crimp_twin-compile', daemon=True)
    reader.start()
    try:
        while proc.poll() is None:
            if not alive():
                proc.terminate()
                proc.wait()
                return None
            while lines:
                progress(lines.pop(0))
            time.sleep(poll_s)
        reader.join()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
    for line in lines if alive() else ():
        progress(line)
    if proc.returncode != 0:
        progress('%s: the warm-up failed (exit status %d); the kernels compile when first '
                 'called' % (prog, proc.returncode))
        return False
    return True


def _preload():
    try:
        fits, _ = _jit.cache_status()
        if fits:  # else the node compiles, saying so, while it shows LOADING
            _stepper(load_tool())
    except Exception:  # noqa: B902  (the node's own warm-up reports what fails)
        pass


def preload_stepper():
    """
    Load the stepper's compiled kernels in a daemon thread; return the thread.

    ``sim`` starts it before it imports rclpy: numba links the cached machine code
    (mostly in LLVM, outside the GIL) while rclpy loads and the node is made, so the
    node's own warm-up finds the kernels loaded (numba's compiler lock orders the two).
    Only a cache that fits this machine is loaded; nothing is compiled here.
    """
    thread = threading.Thread(target=_preload, name='crimp_twin-preload', daemon=True)
    thread.start()
    return thread
