"""The child process that runs one FMU for :class:`cosim.fmi.isolated.IsolatedFMU`.

Started as ``python -m cosim.fmi.child READ_FD WRITE_FD`` (a plain subprocess, so that it
also works under a daemonic parent such as a Dask worker). It builds the same in-process
component the master would, and answers the messages of :mod:`cosim.fmi.wire` until it is
told to terminate or its input pipe closes (the master's process has gone).
"""

from __future__ import annotations

import os
import pickle
import struct
import sys

__all__ = ["serve"]


def serve(rfd: int, wfd: int) -> None:
    from cosim.core.errors import CosimError, SimulationError
    from cosim.fmi import wire
    from cosim.fmi.instance import FMUEnded
    import fmpy  # noqa: F401  (imported before "ready", so start-up is not step time)
    import scipy.integrate  # noqa: F401

    def reply(op, payload=b""):
        wire.send(wfd, wire.pack(op, payload))

    reply(b"V", pickle.dumps("ready"))
    comp = None
    step = out = None
    out_len = 0
    step_len = -1
    read = os.read
    # a child may run several FMUs of one system (cosim.fmi.isolated.ChildGroup): each
    # in a slot; ``C`` chooses the slot the next message is for, ``G`` steps a batch
    slots: dict[int, tuple] = {}   # slot -> (component, inputs struct)
    batch = struct.Struct("<qI")
    member = struct.Struct("<Iq")
    while True:
        try:
            data = read(rfd, 1 << 16)
            if len(data) != step_len:  # not a whole step message: the general path
                data = wire.recv_exactly(rfd, data)
        except (EOFError, OSError):
            break  # the master's process is gone
        op = data[4:5]
        try:
            if op == b"D":
                tick, n, *w = step.unpack_from(data, 5)
                comp.set_inputs(w)
                try:
                    comp.do_step(tick, n)
                except FMUEnded as exc:
                    reply(b"X", pickle.dumps((exc.time, exc.message,
                                              list(comp.get_outputs()))))
                    continue
                except CosimError:
                    raise
                except Exception as exc:  # as the master would name it
                    raise SimulationError(comp.name, f"step failed: {exc}",
                                          time=comp.t0 + tick * comp.h) from exc
                wire.send(wfd, out.pack(out_len, b"O", *comp.get_outputs()))
            elif op == b"G":
                tick, count = batch.unpack_from(data, 5)
                at, ys = 5 + batch.size, []
                for _ in range(count):
                    slot, n = member.unpack_from(data, at)
                    c, ins = slots[slot]
                    at += member.size
                    c.set_inputs(list(ins.unpack_from(data, at)))
                    at += ins.size
                    try:
                        c.do_step(tick, n)
                    except FMUEnded as exc:
                        ys += list(c.get_outputs())
                        reply(b"Y", pickle.dumps((slot, exc.time, exc.message, ys)))
                        break
                    except CosimError:
                        raise
                    except Exception as exc:  # as the master would name it
                        raise SimulationError(c.name, f"step failed: {exc}",
                                              time=c.t0 + tick * c.h) from exc
                    ys += c.get_outputs()
                else:
                    wire.send(wfd, struct.pack(f"<Ic{len(ys)}d", 1 + 8 * len(ys), b"O", *ys))
            elif op == b"C":
                comp = slots[struct.unpack_from("<I", data, 5)[0]][0]
                reply(b"V", pickle.dumps(None))
            elif op == b"S":
                body = data[5:]
                cfg = pickle.loads(body)
                comp = cfg["cls"](cfg["path"], cfg["name"], **cfg["kw"])
                extra = cfg["extra"]
                comp.on_setup = lambda h: extra
                comp.t0 = cfg.get("t0", 0.0)
                comp.setup(cfg["h"])
                slots[cfg.get("slot", 0)] = (comp, struct.Struct(f"<{len(comp.inputs)}d"))
                step = struct.Struct(f"<qq{len(comp.inputs)}d")
                step_len = 5 + step.size
                out = struct.Struct(f"<Ic{len(comp.outputs)}d")
                out_len = out.size - 4
                wire.send(wfd, out.pack(out_len, b"O", *comp.get_outputs()))
            elif op == b"P":
                comp.set_inputs(pickle.loads(data[5:]))
                comp.settle()
                reply(b"V", pickle.dumps(list(comp.get_outputs())))
            elif op == b"L":
                reply(b"V", pickle.dumps(list(getattr(comp, "events", ()))))
            elif op == b"R":
                reply(b"V", pickle.dumps(comp.read(pickle.loads(data[5:]))))
            elif op == b"W":
                name, value = pickle.loads(data[5:])
                comp.set_value(name, value)
                reply(b"V", pickle.dumps(None))
            elif op == b"T":
                if comp is not None:
                    comp.terminate()
                for slot, (c, _) in list(slots.items()):
                    if c is comp:
                        del slots[slot]
                reply(b"V", pickle.dumps(None))
                if not slots:  # the last FMU of the process
                    break
                comp = None
        except CosimError as exc:
            reply(b"E", wire.error_fields(exc))
        except Exception as exc:  # a read of a variable that is not there, ...
            name = comp.name if comp is not None else "fmu"
            reply(b"E", wire.error_fields(SimulationError(name, f"{type(exc).__name__}: "
                                                                f"{exc}")))


def _die_with_parent() -> None:
    """Linux: be killed when the master's thread ends, so that an FMU stuck in a call
    does not outlive a master that was itself killed (its pipes cannot tell it then)."""
    try:
        import ctypes
        import signal
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


if __name__ == "__main__":
    _die_with_parent()
    if len(sys.argv) > 3 and int(sys.argv[3]) >= 0:
        try:  # the master's processor: the two take turns (see cosim.fmi.isolated)
            os.sched_setaffinity(0, {int(sys.argv[3])})
        except (AttributeError, OSError):
            pass
    serve(int(sys.argv[1]), int(sys.argv[2]))
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # no interpreter teardown: the master waits for this exit at terminate
