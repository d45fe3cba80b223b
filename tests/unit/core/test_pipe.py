"""The one child-process pipe (cosim.core.pipe): framing, operation codes, errors."""

from __future__ import annotations

import io
import os
import pickle

import pytest

from cosim.core import pipe
from cosim.core.errors import ConfigurationError, CosimError, SimulationError
from cosim.core.pipe import Op
from cosim.fmi.instance import FMUEnded
from cosim.models.plate import BallOffPlate


@pytest.mark.parametrize("exc", [
    ConfigurationError("plant", "bad period", variable="period", time=None,
                       expected="a multiple of 0.001 s"),
    SimulationError("ctrl", "step failed: boom", time=0.25),
    BallOffPlate("plant", "ball left the plate at u=0.2100 m", variable="u", time=1.5,
                 expected="|u| <= 0.2 m"),
    FMUEnded("plant", "terminateSimulation at 0.7 s", time=0.7, path="a.fmu"),
])
def test_an_error_crosses_as_itself(exc):
    exc.result = object()  # the run's record stays in the process that ran it
    back = pipe.load_error(pipe.dump_error(exc))
    assert type(back) is type(exc) and str(back) == str(exc)
    assert (back.component, back.variable, back.time, back.expected, back.detail) == \
        (exc.component, exc.variable, exc.time, exc.expected, exc.detail)
    assert back.exit_code == exc.exit_code and back.result is None
    assert vars(back).keys() == vars(exc).keys() - {"result"}
    assert isinstance(pickle.loads(pickle.dumps(exc)), CosimError)


def test_an_exception_that_does_not_pickle_arrives_as_its_name_and_text():
    class Local(Exception):  # a class of a function: pickle cannot find it
        pass

    back = pipe.load_error(pipe.dump_error(Local("the FMU said no")))
    assert isinstance(back, pipe.RemoteError) and isinstance(back, SimulationError)
    assert str(back) == "component 'worker': Local: the FMU said no"


def test_messages_on_a_stream_and_on_a_descriptor():
    buf = io.BytesIO()
    pipe.write_message(buf, Op.CALL, b"abc")
    pipe.write_message(buf, Op.ANSWER, b"")
    raw = buf.getvalue()
    assert raw[:5] == pipe.HEAD.pack(4, Op.CALL) and len(raw) == 5 + 3 + 5
    buf.seek(0)
    assert pipe.read_message(buf) == (Op.CALL, b"abc")
    assert pipe.read_message(buf) == (Op.ANSWER, b"")
    assert pipe.read_message(buf) is None                      # the end of the stream
    assert pipe.read_message(io.BytesIO(raw[:6])) is None      # cut inside a payload
    r, w = os.pipe()
    try:
        big = bytes(range(256)) * 1000                         # more than one read
        msg = pipe.pack(Op.VALUE, big)
        pid = os.fork()
        if pid == 0:  # a writer on the other end, as a child process is
            os.close(r)
            pipe.send(w, msg)
            os._exit(0)
        os.close(w)
        data = pipe.recv_exactly(r, os.read(r, 10))
        os.waitpid(pid, 0)
        assert data == msg
        with pytest.raises(EOFError):
            pipe.recv_exactly(r, b"")
    finally:
        os.close(r)


def test_the_operation_codes_are_one_byte_each_and_distinct():
    codes = {k: v for k, v in vars(Op).items() if k.isupper()}
    assert all(isinstance(v, bytes) and len(v) == 1 for v in codes.values())
    assert len(set(codes.values())) == len(codes) == 19
