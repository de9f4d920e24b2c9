"""A slow but honest evaluator, in real rclpy (Jazzy), for tests/dds/evaluators.rs:
it serves the Evaluate action at SERVE and answers each goal with the costs
the evaluator at TARGET gives (the true ones), but only DELAY seconds a
program after the goal came (a slow host, or a slow link).

usage: rclpy_slow_proxy.py SERVE TARGET DELAY
"""
import sys
import time

import rclpy
from rclpy.action import ActionClient, ActionServer
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from telecube_msgs.action import Evaluate


def wait(future):
    while not future.done():
        time.sleep(0.005)
    return future.result()


def main():
    serve, target, delay = sys.argv[1], sys.argv[2], float(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node("slow_proxy")
    group = ReentrantCallbackGroup()
    behind = ActionClient(node, Evaluate, target, callback_group=group)

    def execute(handle):
        came = time.monotonic()
        sent = wait(behind.send_goal_async(handle.request))
        if not sent.accepted:
            handle.abort()
            return Evaluate.Result(error="the evaluator behind refused it")
        answer = wait(sent.get_result_async()).result
        time.sleep(max(0.0, delay * len(handle.request.programs) - (time.monotonic() - came)))
        handle.succeed()
        return answer

    ActionServer(node, Evaluate, serve, execute_callback=execute, callback_group=group)
    if not behind.wait_for_server(timeout_sec=30.0):
        raise SystemExit(f"no evaluator at {target}")
    print("proxy ready", flush=True)
    executor = MultiThreadedExecutor(num_threads=8)
    executor.add_node(node)
    executor.spin()


if __name__ == "__main__":
    main()
