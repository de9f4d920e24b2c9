"""Real rclpy (Jazzy) as a client of the evaluator's action, for tests/dds/evaluators.rs:
users can drive evaluators (or write their own) in Python.

usage: rclpy_evaluate.py ACTION GOALS_JSON OUT_JSON

GOALS_JSON is a list of goals (telecube_msgs/action/Evaluate fields as JSON).
For each, an rclpy ActionClient sends the goal to ACTION, records whether it
was accepted, every feedback, the final status and the result; OUT_JSON gets
the list of those.
"""
import json
import sys
from pathlib import Path

import rclpy
from rclpy.action import ActionClient
from telecube_msgs.action import Evaluate


def main():
    action, goals, out = sys.argv[1], json.loads(Path(sys.argv[2]).read_text()), Path(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node("evaluate_client")
    client = ActionClient(node, Evaluate, action)
    if not client.wait_for_server(timeout_sec=30.0):
        raise SystemExit(f"no action server at {action}")
    answers = []
    for g in goals:
        goal = Evaluate.Goal()
        for k, v in g.items():
            setattr(goal, k, v)
        feedback = []
        sent = client.send_goal_async(goal, feedback_callback=lambda f: feedback.append(
            {"done": f.feedback.done, "total": f.feedback.total, "cores": f.feedback.cores}))
        rclpy.spin_until_future_complete(node, sent, timeout_sec=30.0)
        handle = sent.result()
        if handle is None or not handle.accepted:
            answers.append({"accepted": False})
            continue
        result = handle.get_result_async()
        rclpy.spin_until_future_complete(node, result, timeout_sec=60.0)
        r = result.result()
        answers.append({"accepted": True, "status": r.status, "costs": list(r.result.costs),
                        "module_ticks": r.result.module_ticks, "cores": r.result.cores,
                        "error": r.result.error, "feedback": feedback})
    out.write_text(json.dumps(answers))
    node.destroy_node()
    rclpy.shutdown()
    print(f"{len(answers)} goals answered")


if __name__ == "__main__":
    main()
