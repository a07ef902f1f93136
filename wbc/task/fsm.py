"""A small generic finite state machine: states with enter/update/exit, transitions on events.

Each :class:`TaskState` reacts to ``update(ctx, t)`` by returning an event name (or None to stay).
The machine looks the event up in the state's transition table and moves to the next state,
calling ``exit`` on the old and ``enter`` on the new one. Every state may carry a timeout [s]:
when it is exceeded the machine raises the ``"timeout"`` event for it. Two terminal states end a
run: ``DONE`` and ``FAILED``; a failure carries its reason.

Every transition is recorded (state, start time, end time, outcome event) so a run can report
its timeline.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from wbc.errors import InvalidInputError

DONE = "done"
FAILED = "failed"


@dataclass
class Transition:
    """One visit of a state: [t_start, t_end] and the event that ended it."""

    state: str
    t_start: float
    t_end: float | None = None
    outcome: str | None = None


class TaskState:
    """Base class of the machine's states. Subclasses override the hooks they need.

    Attributes:
        name: Unique state name.
        transitions: {event: next state name}.
        timeout: Seconds after ``enter`` when the ``"timeout"`` event fires (None: never).
    """

    name: str = "state"

    def __init__(self, name: str | None = None, transitions: dict[str, str] | None = None,
                 timeout: float | None = None):
        if name is not None:
            self.name = name
        self.transitions: dict[str, str] = dict(transitions or {})
        self.timeout = timeout

    def enter(self, ctx: Any, t: float) -> None:
        """Called once when the state becomes active."""

    def update(self, ctx: Any, t: float) -> str | None:
        """Called every tick while active; return an event name to leave the state."""
        return None

    def exit(self, ctx: Any, t: float) -> None:
        """Called once when the state is left."""


@dataclass
class StateMachine:
    """Runs states by their transition tables.

    Attributes:
        states: By name.
        initial: Name of the first state.
        log: The transitions so far.
        failure_reason: Why the machine ended in FAILED (set by ``fail``).
        recovered_from: The reason of the last failure that a transition recovered from.
    """

    states: dict[str, TaskState]
    initial: str
    log: list[Transition] = field(default_factory=list)
    failure_reason: str | None = None
    recovered_from: str | None = None
    current: str | None = None
    _t_enter: float = 0.0

    def __post_init__(self) -> None:
        names = set(self.states) | {DONE, FAILED}
        if self.initial not in self.states:
            raise InvalidInputError(f"initial state {self.initial!r} is not among the states: "
                                    f"{', '.join(sorted(self.states))}")
        for state in self.states.values():
            for event, target in state.transitions.items():
                if target not in names:
                    raise InvalidInputError(
                        f"state {state.name!r}: event {event!r} leads to unknown state "
                        f"{target!r}; states: {', '.join(sorted(names))}")

    @classmethod
    def of(cls, states: list[TaskState], initial: str | None = None) -> StateMachine:
        """A machine of ``states`` keyed by their names, starting at ``initial`` (default: the
        first state).

        Raises:
            InvalidInputError: Two states share a name, or a transition leads to no state.
        """
        by_name: dict[str, TaskState] = {}
        for s in states:
            if s.name in by_name:
                raise InvalidInputError(f"duplicate state name {s.name!r}")
            by_name[s.name] = s
        return cls(states=by_name, initial=initial or states[0].name)

    @property
    def finished(self) -> bool:
        """True once the machine is in DONE or FAILED."""
        return self.current in (DONE, FAILED)

    @property
    def succeeded(self) -> bool:
        """True once the machine is in DONE."""
        return self.current == DONE

    def start(self, ctx: Any, t: float) -> None:
        """Enter the initial state at time t [s]."""
        self._enter(self.initial, ctx, t)

    def fail(self, reason: str) -> str:
        """Record a failure reason; returns the ``"fail"`` event for ``update`` to return."""
        self.failure_reason = reason
        return "fail"

    def abort(self, ctx: Any, t: float, reason: str) -> None:
        """End the run now in FAILED with ``reason`` (e.g. a monitor saw the object slip)."""
        if self.finished:
            return
        self.failure_reason = reason
        if self.current in self.states:
            self.states[self.current].exit(ctx, t)
            self.log[-1].t_end = t
            self.log[-1].outcome = "abort"
        self._enter(FAILED, ctx, t)

    def step(self, ctx: Any, t: float) -> None:
        """Update the active state and follow at most one transition."""
        if self.current is None:
            self.start(ctx, t)
        if self.finished or self.current is None:
            return
        state = self.states[self.current]
        event = state.update(ctx, t)
        if event is None and state.timeout is not None and t - self._t_enter > state.timeout:
            event = "timeout"
            if self.failure_reason is None:
                self.failure_reason = (f"state {state.name!r} timed out after "
                                       f"{state.timeout:g} s")
        if event is None:
            return
        target = state.transitions.get(event)
        if target is None:
            target = FAILED
            if event != "fail" or self.failure_reason is None:
                self.failure_reason = self.failure_reason or (
                    f"state {state.name!r} raised event {event!r} with no transition")
        elif target != FAILED and event in ("fail", "timeout"):
            # Recovered: the reason is kept for the recovery state but no longer ends the run.
            self.recovered_from, self.failure_reason = self.failure_reason, None
        state.exit(ctx, t)
        self.log[-1].t_end = t
        self.log[-1].outcome = event
        self._enter(target, ctx, t)

    def _enter(self, name: str, ctx: Any, t: float) -> None:
        self.current = name
        self._t_enter = t
        self.log.append(Transition(state=name, t_start=t))
        if name in self.states:
            self.states[name].enter(ctx, t)
        else:  # terminal
            self.log[-1].t_end = t
            self.log[-1].outcome = name
