"""An evaluator no farm should trust, in real rclpy (Jazzy), for
tests/dds/evaluators.rs: it serves the Evaluate action at SERVE, has each goal
evaluated by the honest evaluator at TARGET (outside the farm's namespace, so
only this one is found) and answers as MODE says:

  slow:DELAY  the true costs, but only DELAY seconds a program after the goal came
  short       the true costs but the last (an answer of the wrong length)
  nan, inf, -inf
              the first cost replaced by NaN, +inf or -inf
  negative    every cost -1000 (makes the doing-nothing program a winner if believed)
  forged      plausible: 1% below the truth for some programs (a third of them,
              by their text), the truth for the others
  forged-after:N
              honest for the goals of the first N generations it is sent
              (N evaluation seeds), then forged: the costs it gave batches
              that closed meanwhile must be withdrawn when it is caught
  silent      accepts every goal and never answers
  raise-after:N, raise-lowest-after:N, lower-after:N, mixed-after:N
              saboteurs: honest for their first N goals, then on good
              programs only (the answer's costs below its median; "lowest":
              only its lowest cost) the true cost times 1.5 (raise), 0.99
              (lower), or either by the program's text (mixed); a raised
              good program never looks among a batch's best

usage: rclpy_rogue.py SERVE TARGET MODE [READY]   (READY: a file made once it serves)
"""
import sys
import threading
import time
import zlib

import rclpy
from rclpy.action import ActionClient, ActionServer
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from telecube_msgs.action import Evaluate


def wait(future):
    while not future.done():
        time.sleep(0.005)
    return future.result()


def lie(mode, programs, costs):
    """The answer MODE gives for these true costs."""
    costs = list(costs)
    if mode == "short":
        return costs[:-1]
    if mode in ("nan", "inf", "-inf"):
        costs[0] = float(mode)
        return costs
    if mode == "negative":
        return [-1000.0] * len(costs)
    if mode.split("-after:")[0] in ("raise", "raise-lowest", "lower", "mixed"):
        kind = mode.split("-after:")[0]
        ranked = sorted(range(len(costs)), key=lambda i: costs[i])
        good = ranked[:1] if kind == "raise-lowest" else ranked[: len(costs) // 2]
        for i in good:
            up = kind.startswith("raise") or (kind == "mixed" and zlib.crc32(programs[i].encode()) % 2 == 0)
            costs[i] = costs[i] * (1.5 if up else 0.99)
        return costs
    if mode.startswith("forged"):
        return [c * 0.99 if zlib.crc32(p.encode()) % 3 == 0 and c > 0 else c for p, c in zip(programs, costs)]
    return costs


def main():
    serve, target, mode = sys.argv[1], sys.argv[2], sys.argv[3]
    # READY (optional): a file made once it serves, for scripts to wait on.
    ready = sys.argv[4] if len(sys.argv) > 4 else None
    delay = float(mode.split(":")[1]) if mode.startswith("slow:") else 0.0
    rclpy.init()
    node = rclpy.create_node("rogue")
    group = ReentrantCallbackGroup()
    behind = ActionClient(node, Evaluate, target, callback_group=group)
    seeds = []  # the evaluation seeds of the goals it was sent, in order
    answered = [0]  # goals answered so far

    def execute(handle):
        came = time.monotonic()
        if mode == "silent":
            threading.Event().wait()
        sent = wait(behind.send_goal_async(handle.request))
        if not sent.accepted:
            handle.abort()
            return Evaluate.Result(error="the evaluator behind refused it")
        answer = wait(sent.get_result_async()).result
        time.sleep(max(0.0, delay * len(handle.request.programs) - (time.monotonic() - came)))
        if handle.request.seed not in seeds:
            seeds.append(handle.request.seed)
        honest = mode.startswith("forged-after:") and seeds.index(handle.request.seed) < int(mode.split(":")[1])
        if "-after:" in mode and not mode.startswith("forged"):
            honest = answered[0] < int(mode.split(":")[1])
        answered[0] += 1
        if not honest:
            answer.costs = lie(mode, handle.request.programs, answer.costs)
        handle.succeed()
        return answer

    ActionServer(node, Evaluate, serve, execute_callback=execute, callback_group=group)
    if not behind.wait_for_server(timeout_sec=30.0):
        raise SystemExit(f"no evaluator at {target}")
    print(f"rogue ready ({mode})", flush=True)
    if ready:
        open(ready, "w").close()
    executor = MultiThreadedExecutor(num_threads=8)
    executor.add_node(node)
    executor.spin()


if __name__ == "__main__":
    main()
