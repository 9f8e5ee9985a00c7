"""One `main()` for every node: init, build, spin, shut down cleanly.

ros2/demos style (the spin ends on SIGINT/SIGTERM or ExternalShutdownException;
destroy_node and try_shutdown in finally), plus what every node here needs:

- bad ROS arguments or a bad start-up parameter value exit with one
  `[FATAL]` line and code 2 instead of a traceback (startup_errors);
- SIGINT and SIGTERM only *request* a stop. rclpy's own handlers chain to
  Python's KeyboardInterrupt, which can land anywhere: inside a callback that
  is writing a bag chunk, or inside the shutdown itself when Ctrl-C reaches a
  process group and a supervisor then forwards a second SIGINT. Measured:
  two SIGINTs 0 ms apart left the recorder's MCAP without its footer. With a
  flag-setting handler the spin loop ends between callbacks and the clean-up
  (checkpoint, bag footer) always runs to the end.

The executor is the SingleThreadedExecutor. A node that sets `hot_path`
(hot_path.enable_hot_path: the mixer and the base controllers) has its
per-tick subscriptions served by hot_path.HotPathLoop on the main thread and
everything else by the executor on a background thread, under one lock,
unless rclpy_private.lean_loop_unavailable() names a reason not to (an
unchecked rclpy version, a missing internal, IMPROPER_ROS_EXECUTOR=plain):
then the plain executor serves everything, and the log says why.
rclpy's experimental EventsExecutor would avoid rebuilding the wait set per
callback too, but in the Jazzy wheels measured here it spins at full CPU
without running callbacks and ignores SIGINT; IMPROPER_ROS_EXECUTOR=events
selects it for experiments.
"""

from __future__ import annotations

import gc
import os
import signal
import threading
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from improper_ros.nodes.executable_help import answer_help, executable_of
from improper_ros.nodes.hot_path import ColdPathThread, HotPathGroup, HotPathLoop
from improper_ros.nodes.rclpy_private import RCLError, lean_loop_unavailable, plain_executor_forced
from improper_ros.nodes.startup_errors import build_or_exit, init_or_exit

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def install_stop_request() -> threading.Event:
    """SIGINT/SIGTERM set the returned event (again and again) instead of raising."""
    stop = threading.Event()

    def request_stop(signum: int, frame: object) -> None:
        # set() from another thread: the handler may interrupt this thread inside stop.wait()
        # while it holds the event's (non-reentrant) lock
        threading.Thread(target=stop.set, daemon=True).start()

    for signum in STOP_SIGNALS:
        signal.signal(signum, request_stop)
    return stop


def ignore_stop_signals() -> None:
    """For a process that is exiting: Python's finalisation resets handlers it installed to SIG_DFL
    (a late SIGINT would then kill the process with -2), but leaves SIG_IGN alone."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)


def make_executor():
    """SingleThreadedExecutor, or the EventsExecutor with IMPROPER_ROS_EXECUTOR=events."""
    if os.environ.get("IMPROPER_ROS_EXECUTOR", "single") == "events":
        try:
            from rclpy.experimental import EventsExecutor

            return EventsExecutor()
        except ImportError:
            pass
    return SingleThreadedExecutor()


def run_node(
    make_node: Callable[[], Node],
    args: list[str] | None = None,
    before_destroy: Callable[[Node], None] | None = None,
    done: Callable[[Node], bool] | None = None,
) -> None:
    """Spin make_node() until shutdown, or until done(node) is true (a simulator that finished).

    `--help` or `-h` prints the parameters of the executable (improper_ros.nodes.<exe>_node, the module
    that defines make_node) and exits 0 before anything of ROS starts."""
    answer_help(executable_of(make_node), args)
    init_or_exit(args, signal_handler_options=SignalHandlerOptions.NO)
    stop = install_stop_request()
    node = build_or_exit(make_node)
    # start-up objects (modules, message classes, the node) to the permanent generation: the cyclic
    # collector's full passes then scan only what the run allocates (shorter pauses mid-tick)
    gc.freeze()
    executor = make_executor()
    executor.add_node(node)
    spin_once, cold_path = executor.spin_once, None
    group = getattr(node, "hot_path", None)
    if isinstance(group, HotPathGroup):
        unavailable = lean_loop_unavailable()
        if unavailable is not None:
            log = node.get_logger().info if plain_executor_forced() else node.get_logger().warning
            log(f"plain SingleThreadedExecutor, lean loop off: {unavailable}")
        else:
            # per-tick subscriptions on this thread, everything else on a background one (see hot_path)
            hot_path = HotPathLoop(node, group, node.callback_lock)
            cold_path = ColdPathThread(executor, node.callback_lock)
            cold_path.start()
            spin_once = hot_path.spin_once
    try:
        # the 0.1 s wait bounds how long a stop request waits for the loop to notice it
        while not stop.is_set() and rclpy.ok() and not (done is not None and done(node)):
            spin_once(timeout_sec=0.1)
            if cold_path is not None and cold_path.error is not None:
                raise cold_path.error
    except ExternalShutdownException:
        pass
    except RCLError:
        # an external shutdown can invalidate the context while the executor builds its wait set
        if rclpy.ok():
            raise
    finally:
        if cold_path is not None:
            cold_path.stop()
            hot_path.destroy()
        if before_destroy is not None:
            before_destroy(node)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        if stop.is_set():
            ignore_stop_signals()
