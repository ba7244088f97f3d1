"""The client's deadline: one bound over all of a call's attempts and waits (10 s by default),
each attempt's timeout cut to what the deadline leaves, a report before every retry, and no
non-finite number sent as null. Time is a clock the tests advance, so nothing here waits."""

from __future__ import annotations

import math
import socket

import httpx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.client import DEFAULT_DEADLINE_S, Client, DeadlineExceeded, Retry
from execplain.rules.errors import InputError


class Clock:
    """Seconds that pass only when a sleep or a timed-out attempt says so."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds


def stalled_transport(clock: Clock, timeouts: list[float]) -> httpx.MockTransport:
    """Every attempt waits its whole read timeout and times out, as a stopped server does."""

    def handler(request: httpx.Request) -> httpx.Response:
        read = request.extensions["timeout"]["read"]
        timeouts.append(read)
        clock.now += read
        raise httpx.ReadTimeout("timed out", request=request)

    return httpx.MockTransport(handler)


def test_the_default_deadline_is_ten_seconds_or_less() -> None:
    assert DEFAULT_DEADLINE_S <= 10.0
    with Client("http://x") as c:
        assert c.deadline_s == DEFAULT_DEADLINE_S


@settings(max_examples=60, deadline=None)
@given(
    deadline=st.floats(0.05, 30.0),
    timeout=st.one_of(st.none(), st.floats(0.01, 40.0)),
    retries=st.integers(0, 8),
)
def test_a_stalled_server_is_given_up_within_the_deadline(deadline: float, timeout: float | None, retries: int) -> None:
    clock, timeouts, retried = Clock(), [], []
    with Client(
        "http://x",
        timeout=timeout,
        deadline_s=deadline,
        retries=retries,
        transport=stalled_transport(clock, timeouts),
        sleep=clock.sleep,
        clock=clock,
        on_retry=retried.append,
    ) as c:
        with pytest.raises(Exception) as caught:
            c.sample(1, {"handle_min": [0.0]})
    assert clock.now <= deadline + 1e-9
    assert all(t <= (timeout or math.inf) + 1e-9 for t in timeouts)
    assert len(retried) == len(timeouts) - 1  # every attempt but the first was announced
    if not isinstance(caught.value, DeadlineExceeded):  # the attempts ran out before the deadline did
        assert len(timeouts) == retries + 1 and clock.now < deadline
    else:
        assert caught.value.code == "deadline" and caught.value.attempts == len(timeouts)


def test_each_retry_is_reported_with_its_reason_wait_and_time_left() -> None:
    clock, timeouts, retried = Clock(), [], []
    with Client(
        "http://x",
        timeout=1.0,
        deadline_s=10.0,
        retries=20,
        transport=stalled_transport(clock, timeouts),
        sleep=clock.sleep,
        clock=clock,
        on_retry=retried.append,
    ) as c:
        with pytest.raises(DeadlineExceeded, match="within the deadline of 10 s"):
            c.explain(1, {}, {})
    first: Retry = retried[0]
    assert (first.method, first.path, first.attempt) == ("POST", "/v1/models/1/explain", 1)
    assert "ReadTimeout" in first.reason and first.wait_s > 0 and first.remaining_s == pytest.approx(9.0)


def test_a_call_deadline_overrides_the_clients() -> None:
    clock, timeouts = Clock(), []
    with Client("http://x", deadline_s=10.0, transport=stalled_transport(clock, timeouts), sleep=clock.sleep, clock=clock) as c:
        with pytest.raises(DeadlineExceeded):
            c.model(1, deadline_s=0.5)
    assert clock.now <= 0.5 + 1e-9


def test_a_real_listener_that_never_answers_is_given_up_at_the_deadline() -> None:
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(8)
        with Client(f"http://127.0.0.1:{listener.getsockname()[1]}", deadline_s=0.3) as c:
            with pytest.raises(DeadlineExceeded):
                c.health()


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_numbers_are_refused_naming_the_field_before_sending(bad: float) -> None:
    sent: list[httpx.Request] = []
    transport = httpx.MockTransport(lambda r: sent.append(r) or httpx.Response(200, json={}))
    with Client("http://x", transport=transport) as c:
        with pytest.raises(InputError, match="finite") as caught:
            c.explain(1, {"handle_min": [0.1, bad, 0.3]}, {"dx": 0.0})
    assert caught.value.field == "context.handle_min[1]" and not sent


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan])
def test_a_deadline_must_be_positive(bad: float) -> None:
    with pytest.raises(InputError) as caught:
        Client("http://x", deadline_s=bad)
    assert caught.value.field == "deadline_s"
