"""Real rclpy (Jazzy) clients of the evaluator's action trying to lock others
out, for tests/dds/evaluators.rs.

usage: rclpy_lockout.py MODE ACTION GOALS_JSON OUT_JSON

GOALS_JSON is a list of goals (telecube_msgs/action/Evaluate fields as JSON).
MODE says what is done with them:

- vanish: sends each goal, waits until it is accepted or rejected, and exits
  without ever asking for a result (a client that is gone).
- flood: sends every goal at once, as fast as rclpy can, and exits 2 s later
  without asking for any result.
- honest: sends each goal in turn and waits for its result; records the
  seconds from sending to the result, the status and the number of costs.
- cancel: sends the first goal, cancels it once its first feedback arrived
  (or after 1 s) and records the cancel answer, the final status and the
  seconds from the cancel to the result.

OUT_JSON gets a list of one record a goal.
"""
import json
import sys
import time
from pathlib import Path

import rclpy
from rclpy.action import ActionClient
from telecube_msgs.action import Evaluate


def make_goal(fields):
    goal = Evaluate.Goal()
    for k, v in fields.items():
        setattr(goal, k, v)
    return goal


def spin_until(node, future, timeout):
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    return future.result() if future.done() else None


def main():
    mode, action = sys.argv[1], sys.argv[2]
    goals, out = json.loads(Path(sys.argv[3]).read_text()), Path(sys.argv[4])
    rclpy.init()
    node = rclpy.create_node(f"lockout_{mode}")
    client = ActionClient(node, Evaluate, action)
    if not client.wait_for_server(timeout_sec=30.0):
        raise SystemExit(f"no action server at {action}")
    records = []
    if mode == "vanish":
        for g in goals:
            handle = spin_until(node, client.send_goal_async(make_goal(g)), 30.0)
            records.append({"accepted": handle is not None and handle.accepted})
    elif mode == "flood":
        futures = [client.send_goal_async(make_goal(g)) for g in goals]
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.01)
        records = [{"accepted": f.done() and f.result() is not None and f.result().accepted}
                   for f in futures]
    elif mode == "honest":
        for g in goals:
            started = time.monotonic()
            handle = spin_until(node, client.send_goal_async(make_goal(g)), 30.0)
            if handle is None or not handle.accepted:
                records.append({"accepted": False, "seconds": time.monotonic() - started})
                continue
            result = spin_until(node, handle.get_result_async(), 120.0)
            records.append({"accepted": True, "seconds": time.monotonic() - started,
                            "status": None if result is None else result.status,
                            "costs": None if result is None else len(result.result.costs)})
    elif mode == "cancel":
        fed = []
        handle = spin_until(node, client.send_goal_async(make_goal(goals[0]),
                                                         feedback_callback=lambda f: fed.append(f)), 30.0)
        if handle is None or not handle.accepted:
            records.append({"accepted": False})
        else:
            result_future = handle.get_result_async()
            end = time.monotonic() + 1.0
            while not fed and time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.01)
            cancelled_at = time.monotonic()
            answer = spin_until(node, handle.cancel_goal_async(), 10.0)
            result = spin_until(node, result_future, 120.0)
            records.append({"accepted": True,
                            "cancel_answered": answer is not None,
                            "canceling": 0 if answer is None else len(answer.goals_canceling),
                            "status": None if result is None else result.status,
                            "seconds_after_cancel": time.monotonic() - cancelled_at,
                            "error": None if result is None else result.result.error})
    else:
        raise SystemExit(f"unknown mode {mode}")
    out.write_text(json.dumps(records))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
