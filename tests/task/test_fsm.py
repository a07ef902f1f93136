"""The generic state machine: transitions, timeouts, failure reasons, the log."""

import pytest

from wbc.errors import InvalidInputError
from wbc.task.fsm import DONE, FAILED, StateMachine, TaskState


class Counter(TaskState):
    """Leaves with 'next' after n updates; records its hooks."""

    def __init__(self, name, n, transitions, timeout=None):
        super().__init__(name, transitions, timeout)
        self.n, self.calls = n, []

    def enter(self, ctx, t):
        self.count = 0
        self.calls.append(("enter", t))

    def update(self, ctx, t):
        self.count += 1
        return "next" if self.count >= self.n else None

    def exit(self, ctx, t):
        self.calls.append(("exit", t))


def run(fsm, dt=0.1, steps=100):
    t = 0.0
    for _ in range(steps):
        fsm.step(None, t)
        if fsm.finished:
            break
        t += dt
    return fsm


def test_states_run_in_order_and_log_their_times():
    a = Counter("a", 3, {"next": "b"})
    b = Counter("b", 2, {"next": DONE})
    fsm = run(StateMachine.of([a, b]))
    assert fsm.succeeded
    assert [x.state for x in fsm.log] == ["a", "b", DONE]
    assert fsm.log[0].t_start == 0.0 and fsm.log[0].t_end == pytest.approx(0.2)
    assert fsm.log[0].outcome == "next"
    assert fsm.log[1].t_start == pytest.approx(0.2) and fsm.log[1].t_end == pytest.approx(0.4)
    assert [c[0] for c in a.calls] == ["enter", "exit"]


def test_timeout_fires_and_names_the_state():
    slow = Counter("slow", 10**9, {"next": DONE}, timeout=0.5)
    fsm = run(StateMachine.of([slow]))
    assert fsm.current == FAILED
    assert "slow" in fsm.failure_reason and "0.5" in fsm.failure_reason
    assert fsm.log[0].outcome == "timeout"


def test_failure_can_recover_and_keeps_the_reason_for_the_recovery_state():
    class Failing(TaskState):
        def update(self, ctx, t):
            return ctx.fail("no IK solution")

    class Ctx:
        pass

    f = Failing("try", {"fail": "recover"})
    rec = Counter("recover", 1, {"next": DONE})
    fsm = StateMachine.of([f, rec])
    ctx = Ctx()
    ctx.fail = fsm.fail
    for t in range(5):
        fsm.step(ctx, float(t))
    assert fsm.succeeded and fsm.failure_reason is None
    assert fsm.recovered_from == "no IK solution"


def test_unhandled_event_fails_with_a_reason():
    fsm = run(StateMachine.of([Counter("a", 1, {})]))
    assert fsm.current == FAILED and "'next'" in fsm.failure_reason


def test_bad_tables_are_rejected():
    with pytest.raises(InvalidInputError, match="unknown state 'nowhere'"):
        StateMachine.of([Counter("a", 1, {"next": "nowhere"})])
    with pytest.raises(InvalidInputError, match="duplicate"):
        StateMachine.of([Counter("a", 1, {}), Counter("a", 1, {})])


def test_abort_ends_in_failed_with_the_reason():
    a = Counter("a", 10, {"next": DONE})
    fsm = StateMachine.of([a])
    fsm.step(None, 0.0)
    fsm.abort(None, 0.5, "object slipped")
    assert fsm.current == FAILED and fsm.failure_reason == "object slipped"
    assert fsm.log[0].outcome == "abort" and fsm.log[0].t_end == 0.5
    assert a.calls[-1] == ("exit", 0.5)
