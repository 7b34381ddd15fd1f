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

"""Shared fixtures of the model tests: the packaged tool and small scenario builders."""

import functools
import os

from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR, load_tool
from crimp_twin.model.params import pack
import numpy as np


@functools.lru_cache(maxsize=None)
def tool(*overrides):
    """Return the packaged M18 tool with dotted-path overrides applied."""
    return load_tool(overrides=overrides)


def packed(*overrides, connector=CONNECTOR):
    return pack(tool(*overrides), connector)


@functools.lru_cache(maxsize=None)
def as_is_crimp():
    """
    Return (CrimpSummary, SimResult) of the as-is crimp: the packaged tool, defaults.

    The reference a test compares another path with (a study's row, a document's figure),
    instead of the figures written into the test; run once per process.
    """
    from crimp_twin.model.crimp import run_crimp
    return run_crimp(tool(), CONNECTOR)


def within_paper(key, value):
    """Assert ``value`` meets the paper's figure ``key`` (crimp_twin.paper.PUBLISHED)."""
    from crimp_twin.paper import PUBLISHED, within
    published = {p.key: p for p in PUBLISHED}[key]
    assert within(published, value), (key, value, published.paper, published.tolerance_pct)


def wait_for(predicate, what, timeout=30.0, poll_s=0.005):
    """
    Wait until ``predicate()`` is true; fail naming ``what`` after ``timeout`` seconds.

    The tests' one way to wait for another thread or process (no sleep that hopes it is
    done by then): the deadline only ends a wait on something that never happens.
    """
    import time
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError('timed out after %g s waiting for %s' % (timeout, what))
        time.sleep(poll_s)


class Spinning:
    """
    Nodes, each spun by a SingleThreadedExecutor of its own in a daemon thread.

    The node tests' harness (a twin and its client nodes, each executor in its thread, as
    a process of several nodes runs them); ``stop`` shuts the executors down and joins the
    threads, and leaves the nodes to their owner to destroy.
    """

    def __init__(self, context, nodes, names=None):
        import threading
        from rclpy.executors import SingleThreadedExecutor
        self.executors, self.threads = [], []
        for k, node in enumerate(nodes):
            ex = SingleThreadedExecutor(context=context)
            ex.add_node(node)
            thread = threading.Thread(target=ex.spin, daemon=True,
                                      name=None if names is None else names[k])
            thread.start()
            self.executors.append(ex)
            self.threads.append(thread)

    def stop(self, timeout_s=5.0):
        for ex in self.executors:
            ex.shutdown(timeout_sec=timeout_s)
        for thread in self.threads:
            thread.join(timeout=timeout_s)


def in_context(make, setup=None):
    """
    Yield ``make(context)`` in an rclpy context of its own, once ``setup(made)`` is done.

    Then close it (its ``close()``), shut the context down and collect the rclpy objects
    here, not in a process forked later (flake8's workers).
    """
    import gc
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    made = make(context)
    try:
        if setup is not None:
            setup(made)
        yield made
    finally:
        made.close()
        rclpy.try_shutdown(context=context)
        del made
        gc.collect()


def fd_jacobian(fun, x, rel=1e-6):
    """Central-difference Jacobian of fun at x (for checking the analytic one)."""
    from crimp_twin.model.simulate import tolerances
    _, typical = tolerances(tool(), atol_scale=1.0)
    n = x.size
    jac = np.empty((n, n))
    for j in range(n):
        h = rel * max(abs(x[j]), 1e-3 * typical[j])
        xp = x.copy()
        xm = x.copy()
        xp[j] += h
        xm[j] -= h
        jac[:, j] = (fun(xp) - fun(xm)) / (2.0 * h)
    return jac


def assert_jacobian_matches(prm, x, u):
    """
    Assert the analytic Jacobian of Eq. 17 equals central differences at (x, u).

    The valve regions are held at those of x, as the integrator holds them over a step
    (a difference across a ball's seat would difference two regions).
    """
    from crimp_twin.model import rhs
    u = np.concatenate([np.asarray(u, float)[:3], rhs.valve_regions(x, prm)])
    jac = rhs.jacobian(0.0, x, u, prm)
    num = fd_jacobian(lambda z: rhs.rhs(0.0, z, u, prm), x)
    scale = np.abs(num).max(axis=1, keepdims=True) + 1e-30
    assert np.all(np.abs(jac - num) <= 2e-4 * scale + 1e-6 * np.abs(num))


def run_python(code, *, pure):
    """Run ``code`` in a fresh interpreter (numba off if ``pure``); return its JSON stdout."""
    import json
    import os
    import subprocess
    import sys
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ)
    env['PYTHONPATH'] = repo + os.pathsep + env.get('PYTHONPATH', '')
    env['NUMBA_DISABLE_JIT'] = '1' if pure else '0'
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, timeout=600, check=True)
    return json.loads(out.stdout)


def script_module(name):
    """Import ``scripts/NAME.py`` (not a package) as a module."""
    return module_at(os.path.join('scripts', name + '.py'), name)


def module_at(rel, name):
    """Import the file ``rel`` of the repository (not in a package) as module ``name``."""
    import importlib.util
    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), rel)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def write_pack_bag(path, tool, n, connector=CONNECTOR):
    """Write ``n`` crimps of the node's stepper on the CP2.0 with its heat, as it records."""
    from crimp_twin.bag.topics import TEMPERATURE_KEYS, TOPICS
    from crimp_twin.bag.writer import BagRecorder
    from crimp_twin.config import load_thermal
    from crimp_twin.config import load_pack
    from crimp_twin.model.stepper import Stepper
    from crimp_twin.twin.heat import PackHeat
    battery = load_pack('cp2.0')
    stepper = Stepper(tool, connector, battery=battery)
    heat = PackHeat(stepper, battery, 25.0, load_thermal())
    keys = [t.key for t in TOPICS if t.role != 'optional'] + [k for k, _ in TEMPERATURE_KEYS]
    with BagRecorder(path, atmospheric_pa=tool.fluid.atmospheric_pressure_pa, topics=keys,
                     battery=tool.battery) as rec:

        def run(seconds, state, stop=False):
            end = stepper.t + seconds
            while stepper.t < end - 1e-12:
                stepper.step_until(stepper.t + 1e-3)
                out = stepper.outputs()
                heat.advance(stepper, out)
                out.update(heat.fields())
                rec.write_outputs(out['t'], dict(out, tool_state=state))
                if stop and (out['latched'] or out['uv_latched']):
                    return

        rec.write_inputs(0.0, trigger=False, retract=False)
        for _ in range(n):
            run(0.5, 'IDLE')
            heat.press(stepper)
            stepper.set_input(trigger=True)
            rec.write_inputs(stepper.t, trigger=True)
            run(tool.solver.time_limit_s, 'ADVANCING', stop=True)
            run(0.3, 'HOLD')
            stepper.set_input(trigger=False, retract=True)
            rec.write_inputs(stepper.t, trigger=False, retract=True)
            run(3.0, 'RETRACT')
            stepper.set_input(retract=False)
            rec.write_inputs(stepper.t, retract=False)
    return heat.fields()
