"""Lockstep ticks per second of a world and N modules over DDS, in real ROS 2
Jazzy rclpy (Fast DDS): the baseline against which our Rust nodes' lockstep
over DDS (benches/dds_lockstep.sh) is compared.

Each tick the world sends every module its view, then waits for a decision
from every module for that tick before starting the next tick, as fast as it
can, in one of two patterns of the same exchange:

  per-module samples (the default): the issue's baseline, "N modules exchanging
    one sample each way per tick". The world publishes one telecube_msgs/ModuleView
    per module on one shared topic (bench/views); each module answers with one
    ModuleDecision on one shared topic (bench/decisions): 2N samples a tick.
  batched (--batched): the same exchange with one sample per process per
    direction, which is what our Rust nodes do, and rclpy's best case. The world
    publishes ONE WorldBodies whose views hold all N ModuleViews (bench/bodies);
    each module process answers with ONE ModuleDecisions holding a decision per
    module of its own (bench/decisions_batched): 1 + P samples a tick.

The modules live in P processes, each ONE rclpy node with one subscription
that demultiplexes the views by module_id to its own trivial per-module
controllers, and one publisher. No physics and no programs: what a tick costs
here is the middleware's share of the lockstep (the samples out and back, every
module process deserializing every view), in the fastest rclpy setup there is
(the EventsExecutor in every process).

Volatile QoS loses samples sent before discovery completes, so the world waits
until all P module processes are matched both ways and re-sends tick 0 every
250 ms until every tick-0 decision is in; the rate leaves tick 0 out:
(ticks - 1) / seconds from the end of tick 0 to the end of the last tick.

  python benches/rclpy_lockstep.py run --modules N [--ticks T] [--processes P] [--batched]
  python benches/rclpy_lockstep.py world --modules N [--ticks T] [--processes P] [--batched]
  python benches/rclpy_lockstep.py modules --lo A --hi B [--batched]  # until SIGTERM/SIGINT

`run` starts the P module processes itself (this script, this interpreter) and
runs the world in-process. Run everything inside nodes/netns-run, with the
environment of tests/interop/setup.sh; ROS_DOMAIN_ID defaults to 91.
"""
import argparse
import json
import os
import subprocess
import sys
import time

os.environ.setdefault("ROS_DOMAIN_ID", "91")  # before rclpy reads it
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

import rclpy  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.task import Future  # noqa: E402
from telecube_msgs.msg import ModuleDecision, ModuleDecisions, ModuleView, WorldBodies  # noqa: E402

# (view type, view topic, decision type, decision topic) of each pattern
PER_MODULE = (ModuleView, "bench/views", ModuleDecision, "bench/decisions")
BATCHED = (WorldBodies, "bench/bodies", ModuleDecisions, "bench/decisions_batched")
RESEND_PERIOD = 0.25  # s between re-sends of tick 0 (and between progress checks)


def qos(depth):
    """Reliable, volatile, keep-last: depth must hold a whole tick of samples."""
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                      history=HistoryPolicy.KEEP_LAST, depth=depth)


def default_depth(n, batched):
    """Twice the samples of a tick in either direction (tick 0 may be re-sent),
    at least 100; batched, a tick is one sample out and one per process back."""
    return 100 if batched else max(100, 2 * n)


def label(batched):
    return "rclpy lockstep (batched)" if batched else "rclpy lockstep"


def spin_until(executor, future):
    """Spins until the future completes or SIGINT/SIGTERM shuts the context down.

    Always with a finite timeout: without one, the EventsExecutor of the PyPI
    Jazzy rclpy (ros-jazzy-rclpy 7.1.6) busy-loops in C++, running no callbacks and ignoring
    shutdown."""
    try:
        while rclpy.ok() and not future.done():
            executor.spin_until_future_complete(future, timeout_sec=1.0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def default_ticks(n):
    return 300 if n <= 9 else 100 if n <= 100 else 20


def split(n, processes):
    """Contiguous module-id ranges (lo, hi), inclusive, one per process."""
    per = -(-n // processes)
    return [(lo, min(lo + per, n) - 1) for lo in range(0, n, per)]


class Controller:
    """One module's controller: answers its view with a decision (and counts them)."""

    def __init__(self, module_id):
        self.module_id = module_id
        self.answered = 0

    def decide(self, view):
        self.answered += 1
        return ModuleDecision(episode=view.episode, tick=view.tick, module_id=self.module_id,
                              arms=view.arms, latches=view.latches, moved_dir=-1, pushed_object=-1,
                              latches_before=view.latches, registers=[0.0] * 4)


def modules_main(lo, hi, depth, batched):
    """One module process: one node, one subscription demultiplexed to modules lo..hi."""
    rclpy.init()  # installs SIGINT/SIGTERM handlers that shut the context down
    node = rclpy.create_node(f"bench_modules_{lo}_{hi}")
    controllers = {i: Controller(i) for i in range(lo, hi + 1)}
    view_type, view_topic, decision_type, decision_topic = BATCHED if batched else PER_MODULE
    decisions = node.create_publisher(decision_type, decision_topic, qos(depth))

    def on_view(view):  # per-module: one ModuleView in, one ModuleDecision out
        controller = controllers.get(view.module_id)
        if controller is not None:  # another process's module
            decisions.publish(controller.decide(view))

    def on_bodies(bodies):  # batched: all views in, this process's decisions out
        decisions.publish(ModuleDecisions(decisions=[
            controllers[v.module_id].decide(v) for v in bodies.views if v.module_id in controllers]))

    node.create_subscription(view_type, view_topic, on_bodies if batched else on_view, qos(depth))
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        spin_until(executor, Future())  # a future that never completes: until killed
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


class World:
    """Publishes the views of a tick, collects its decisions, starts the next tick."""

    def __init__(self, node, n, ticks, processes, timeout, batched):
        self.n, self.ticks, self.processes, self.timeout, self.batched = n, ticks, processes, timeout, batched
        view_type, view_topic, decision_type, decision_topic = BATCHED if batched else PER_MODULE
        profile = qos(default_depth(n, batched))
        self.views = node.create_publisher(view_type, view_topic, profile)
        self.decisions = node.create_subscription(
            decision_type, decision_topic, self.on_decisions if batched else self.on_decision, profile)
        node.create_timer(RESEND_PERIOD, self.on_timer)
        self.tick = -1  # no tick started: still discovering
        self.pending = set()  # modules whose decision for self.tick has not arrived
        self.tick0_sends = 0
        self.ignored = 0  # duplicate or stale decisions (re-sent tick 0 answers twice)
        self.last_progress = time.monotonic()
        self.after_tick0 = None
        self.done = Future()  # result: ticks/s, or an error string

    def make_views(self):
        """The views of the current tick, one ModuleView per module, lazily."""
        return (ModuleView(episode=0, tick=self.tick, module_id=i, cell=[i, 0, 0], arms=0, latches=0,
                           message_from=[]) for i in range(self.n))

    def publish_views(self):
        if self.batched:  # one sample for the whole tick
            self.views.publish(WorldBodies(episode=0, tick=self.tick, size=[self.n, 1, 1],
                                           views=list(self.make_views())))
        else:  # one sample per module
            for view in self.make_views():
                self.views.publish(view)

    def start(self, tick):
        self.tick = tick
        self.pending = set(range(self.n))
        self.last_progress = time.monotonic()
        self.publish_views()

    def on_timer(self):
        if self.done.done():
            return
        if self.tick < 0:
            # All module processes matched both ways (the world's own node
            # neither reads views nor writes decisions).
            if (self.views.get_subscription_count() >= self.processes
                    and self.decisions.get_publisher_count() >= self.processes):
                self.tick0_sends = 1
                self.start(0)
        elif self.tick == 0:  # the first samples after matching may still be lost
            self.tick0_sends += 1
            self.publish_views()
        if time.monotonic() - self.last_progress > self.timeout:
            where = (f"{self.views.get_subscription_count()} of {self.processes} module processes matched"
                     if self.tick < 0 else f"tick {self.tick}, {len(self.pending)} decisions missing")
            self.done.set_result(f"no progress for {self.timeout:.0f} s ({where})")

    def accept(self, d):
        """Counts one module's decision for the current tick once; False if ignored."""
        if d.tick != self.tick or d.module_id not in self.pending or self.done.done():
            self.ignored += 1
            return False
        self.pending.discard(d.module_id)
        return True

    def on_decision(self, d):  # per-module: one ModuleDecision
        if self.accept(d) and not self.pending:
            self.end_tick()

    def on_decisions(self, batch):  # batched: one process's ModuleDecisions
        accepted = [self.accept(d) for d in batch.decisions]  # all of them, no short cut
        if any(accepted) and not self.pending:
            self.end_tick()

    def end_tick(self):
        """Every decision of the tick is in: the next tick, or the result after the last."""
        now = time.perf_counter()
        if self.tick == 0:
            self.after_tick0 = now
        if self.tick == self.ticks - 1:
            self.done.set_result((self.ticks - 1) / (now - self.after_tick0))
        else:
            self.start(self.tick + 1)


def world_main(n, ticks, processes, timeout, verbose, batched, report=None):
    rclpy.init()
    node = rclpy.create_node("bench_world")
    world = World(node, n, ticks, processes, timeout, batched)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        spin_until(executor, world.done)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    result = world.done.result() if world.done.done() else "interrupted"
    if verbose:
        print(f"tick 0 sent {world.tick0_sends} times; {world.ignored} decisions ignored", file=sys.stderr)
    if isinstance(result, str):
        print(f"{label(batched)}: {result}", file=sys.stderr)
        return 1
    print(f"{label(batched)}: {n} modules, {processes} processes, {ticks} ticks: {result:.1f} ticks/s after tick 0")
    if report:
        # For programs, as the nodes' report_file: one JSON object a line.
        with open(report, "a", encoding="utf-8") as f:
            f.write(json.dumps({"type": "lockstep", "label": label(batched), "modules": n, "processes": processes,
                                "ticks": ticks, "ticks_per_second": result}) + "\n")
    return 0


def run_main(n, ticks, processes, timeout, verbose, batched, report=None):
    """The module processes as children of this one, and the world in-process."""
    extra = ["--depth", str(default_depth(n, batched))] + (["--batched"] if batched else [])
    children = [subprocess.Popen([sys.executable, os.path.abspath(__file__), "modules", "--lo", str(lo),
                                  "--hi", str(hi)] + extra) for lo, hi in split(n, processes)]
    try:
        return world_main(n, ticks, len(children), timeout, verbose, batched, report)
    finally:
        for child in children:
            child.terminate()
        for child in children:
            try:
                child.wait(timeout=10)
            except subprocess.TimeoutExpired:
                child.kill()
                child.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    for mode in ("world", "run"):
        p = sub.add_parser(mode)
        p.add_argument("--modules", type=int, required=True)
        p.add_argument("--ticks", type=int, help="default: 300 for N<=9, 100 for N<=100, 20 otherwise")
        p.add_argument("--processes", type=int, default=1)
        p.add_argument("--timeout", type=float, default=60.0, help="seconds without progress before giving up")
        p.add_argument("--verbose", action="store_true", help="tick-0 re-sends and ignored decisions on stderr")
        p.add_argument("--report", help="file to append the result to as a JSON line (type \"lockstep\")")
    p = sub.add_parser("modules")
    p.add_argument("--lo", type=int, required=True)
    p.add_argument("--hi", type=int, required=True)
    p.add_argument("--depth", type=int, help="QoS depth: at least the samples of one tick "
                   "(default: 2000, batched 100)")
    for p in sub.choices.values():
        p.add_argument("--batched", action="store_true",
                       help="one WorldBodies out and one ModuleDecisions per process back per tick")
    args = parser.parse_args()
    if args.mode == "modules":
        depth = args.depth or (100 if args.batched else 2000)
        return modules_main(args.lo, args.hi, depth, args.batched)
    ticks = args.ticks or default_ticks(args.modules)
    if ticks < 2 or args.modules < 1 or not 1 <= args.processes <= args.modules:
        parser.error("need --ticks >= 2 and 1 <= --processes <= --modules")
    main_fn = run_main if args.mode == "run" else world_main
    return main_fn(args.modules, ticks, args.processes, args.timeout, args.verbose, args.batched, args.report)


if __name__ == "__main__":
    sys.exit(main())
