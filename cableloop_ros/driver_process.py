"""The driver (the simulated robot) in a process of its own, as the hardware would be: the
physics and its state topics then have a core's time to themselves instead of sharing one
executor and one GIL with the kinematics, the monitor and the run's own nodes. Real-time runs
(``cableloop run``) use it; lock-step suites keep the driver in process (they step it).

The parent (:class:`DriverProcess`) starts the child with the driver's parameters, waits until
its node is up, and stops it by a message on a pipe (the child also stops on SIGINT/SIGTERM,
and when its parent goes away). :attr:`DriverProcess.exit_reason` names an unexpected exit.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import signal
from typing import Any, Mapping

#: Wall seconds the child is given to build its simulator and join the domain.
START_TIMEOUT = 60.0


class DriverProcessError(RuntimeError):
    """The driver process could not start."""


class DriverProcess:
    """``start()`` returns once the driver node runs (its first state is published);
    ``stop()`` returns once the process has exited (killed after ``timeout``)."""

    def __init__(self, domain_id: int, mechanism: str, overrides: Mapping[str, Any],
                 parameters: Mapping[str, Any], params_file: str | None = None, as_built: Any = None):
        self.spec = {"domain_id": int(domain_id), "mechanism": mechanism, "overrides": dict(overrides),
                     "parameters": dict(parameters), "params_file": params_file, "as_built": as_built}
        self._proc: mp.Process | None = None
        self._conn: Any = None
        self.stopping = False

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    def start(self, timeout: float = START_TIMEOUT) -> "DriverProcess":
        ctx = mp.get_context("spawn")  # never fork a process that runs DDS threads
        parent, child = ctx.Pipe()
        self._proc = ctx.Process(target=_child_main, name="cableloop-driver", daemon=True, args=(self.spec, child))
        self._proc.start()
        child.close()
        self._conn = parent
        if not parent.poll(timeout):
            self.kill()
            raise DriverProcessError(f"the driver process did not start within {timeout:g} s")
        try:
            kind, value = parent.recv()
        except EOFError:
            kind, value = "error", f"it exited with code {self._proc.exitcode}" if self._proc.join(5.0) is None else ""
        if kind != "ready":
            self._proc.join(5.0)
            raise DriverProcessError(f"the driver process failed to start: {value}")
        return self

    def go(self) -> None:
        """Start the clock: the child holds its simulation at t = 0 until the suite's nodes are
        up (building them takes seconds on a busy host; the robot must not run ahead of them)."""
        try:
            self._conn.send(("go", None))
        except (BrokenPipeError, OSError):
            pass

    @property
    def alive(self) -> bool:
        return self._proc is not None and self._proc.is_alive()

    @property
    def exit_reason(self) -> str | None:
        """Why the process ended when nobody asked it to (None while it runs or after stop())."""
        if self._proc is None or self.stopping or self._proc.is_alive():
            return None
        code = self._proc.exitcode
        if code is not None and code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = f"signal {-code}"
            return f"the driver process (pid {self._proc.pid}) was killed by {name}"
        return f"the driver process (pid {self._proc.pid}) exited with code {code}"

    def stop(self, timeout: float = 10.0) -> int | None:
        """Ask the child to stop; its exit code (None if it never ran)."""
        if self._proc is None:
            return None
        self.stopping = True
        try:
            self._conn.send(("stop", None))
        except (BrokenPipeError, OSError):
            pass
        self._proc.join(timeout)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(2.0)
        if self._proc.is_alive():
            self.kill()
        return self._proc.exitcode

    def kill(self) -> None:
        if self._proc is not None and self._proc.is_alive():
            self._proc.kill()
            self._proc.join(5.0)


def _child_main(spec: dict[str, Any], conn: Any) -> None:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from .bag.transport import use_fastdds_profile
    use_fastdds_profile()
    stop = {"requested": False}

    def on_signal(signum: int, frame: Any) -> None:  # Ctrl-C reaches the whole process group
        stop["requested"] = True
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    ctx = Context()
    rclpy.init(args=[], context=ctx, domain_id=spec["domain_id"], signal_handler_options=SignalHandlerOptions.NO)
    try:
        from cableloop_sim import load_mechanism
        from cableloop_sim.as_built import as_built_from, as_built_mechanism

        from .driver_node import DriverNode
        from .parameters import ros_value
        mech = load_mechanism(spec["mechanism"], **spec["overrides"])
        as_built = as_built_from(spec["as_built"])
        extra = {} if as_built is None else {"robot": as_built_mechanism(mech, as_built)}
        params = [Parameter(k, value=v) for k, v in ((k, ros_value(v)) for k, v in spec["parameters"].items())
                  if v is not None]
        kwargs: dict[str, Any] = {"context": ctx, "parameter_overrides": params}
        if spec["params_file"]:
            kwargs["cli_args"] = ["--ros-args", "--params-file", str(spec["params_file"])]
        node = DriverNode(mechanism=mech, **extra, **kwargs)
        from .lifecycle import activate
        activate(node)  # a managed node: configured (its timer created) and active, as in process
    except Exception as exc:  # noqa: BLE001 - reported to the parent, one line
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        rclpy.shutdown(context=ctx)
        return
    held = node._timer is not None
    if held:
        node._timer.cancel()  # until "go" (DriverProcess.go)
    executor = EventsExecutor(context=ctx)
    executor.add_node(node)
    conn.send(("ready", {"pid": os.getpid()}))
    try:
        while ctx.ok() and not stop["requested"]:
            executor.spin_once(timeout_sec=0.05)
            if conn.poll():
                try:
                    kind, _ = conn.recv()
                except EOFError:  # the parent is gone
                    kind = "stop"
                if kind == "stop":
                    break
                if kind == "go" and held:
                    held = False
                    node._wall0 = None  # the pacing starts now
                    node._timer.reset()
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    finally:
        executor.remove_node(node)
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        if ctx.ok():
            rclpy.shutdown(context=ctx)
