"""A typed client of the execplain REST service (sync, on httpx).

Every write (sample, record, learn) carries an ``Idempotency-Key``: one fresh UUID per call, the
same on each of its retries, so the server stores it once however often the answer is lost.
Connection errors, timeouts, 5xx, 408 and 429 are retried with bounded exponential backoff
(``Retry-After`` honoured) until the call's deadline (``deadline_s``, 10 s by default, over all its
attempts and waits); 4xx answers raise the project's errors with the server's ``field``. A
non-finite number is refused before anything is sent, naming its field.
"""

from __future__ import annotations

import dataclasses
import json
import math
import random
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import httpx

from execplain.rules.errors import ExecplainError, InputError, LearningError, ModeNotLearnedError, SamplingError

from ._types import Diagnosis, ExperienceIds, Explanation, Model, Page, Prediction, SampleResult, SampleWhy, decode

__all__ = [
    "Client",
    "SamplerOptions",
    "ClientError",
    "NotFoundError",
    "AuthError",
    "ConflictError",
    "ServiceError",
    "DeadlineExceeded",
    "Retry",
    "RETRY_STATUSES",
    "DEFAULT_DEADLINE_S",
    "find_non_finite",
]

T = TypeVar("T")
RETRY_STATUSES = frozenset({408, 429, 500, 502, 503, 504})
IDEMPOTENCY_HEADER = "Idempotency-Key"
DEFAULT_DEADLINE_S = 10.0  # a robot in the loop waits seconds, not minutes, for one call
_NO_DEADLINE_TIMEOUT_S = 30.0  # per attempt, where neither a timeout nor a deadline is given


class ClientError(ExecplainError):
    """An answer of the service that is none of the core's errors; ``status`` is the HTTP status (0: no answer)."""

    def __init__(self, message: str, *, field: str | None = None, status: int = 0, code: str | None = None) -> None:
        super().__init__(message, field=field)
        self.status, self.code = status, code


class NotFoundError(ClientError):
    """An unknown id (404); ``field`` names it (``model_id``, ``sample_id``)."""


class AuthError(ClientError):
    """A missing or wrong API key (401, 403)."""


class ConflictError(ClientError):
    """The request conflicts with stored state (409)."""


class ServiceError(ClientError):
    """The service did not answer usefully: unreachable, timed out or 5xx on every attempt, or an unexpected status."""


class DeadlineExceeded(ServiceError):
    """No useful answer within the call's deadline (``code`` ``deadline``; ``attempts`` made)."""

    def __init__(self, message: str, *, attempts: int) -> None:
        super().__init__(message, status=0, code="deadline")
        self.attempts = attempts


@dataclass(frozen=True)
class Retry:
    """One retry about to happen (given to ``on_retry``): which call, which attempt failed, why, and the wait before the next."""

    method: str
    path: str
    attempt: int
    reason: str
    wait_s: float
    remaining_s: float | None


def find_non_finite(value: Any, path: str = "") -> str | None:
    """The JSON path of the first NaN or infinite float in ``value`` (None if there is none):
    JSON has no such number, and sent as null it would read as a missing value."""
    stack = [(value, path)]
    while stack:
        v, p = stack.pop()
        if isinstance(v, float):
            if not math.isfinite(v):
                return p or "body"
        elif isinstance(v, Mapping):
            stack.extend((x, f"{p}.{k}" if p else str(k)) for k, x in v.items())
        elif isinstance(v, (list, tuple)):
            stack.extend((x, f"{p}[{i}]") for i, x in enumerate(v))
    return None


@dataclass(frozen=True)
class _Call(Generic[T]):
    """One logical request: retried as a whole, decoded by ``decode``."""

    method: str
    path: str
    decode: Callable[[Any], T]
    body: Any = None
    params: Mapping[str, Any] | None = None
    write: bool = False
    conflict: type[ExecplainError] = ConflictError  # what a 409 "conflict" means for this call
    idempotency_key: str | None = None
    deadline_s: float | None = None  # None: the client's


def _plain(value: Any) -> Any:
    """Arrays and numpy scalars (anything with ``tolist``) as JSON lists and numbers."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _json_bytes(body: Any) -> bytes:
    """The request body as UTF-8 JSON; a NaN or infinity is refused here, naming its field."""
    try:
        return json.dumps(body, allow_nan=False, default=_plain, separators=(",", ":")).encode()
    except ValueError:
        field = find_non_finite(json.loads(json.dumps(body, default=_plain))) or "body"  # a NaN inside an array
        raise InputError("must be a finite number (NaN and infinity have no JSON spelling)", field=field) from None


def error_from_response(response: httpx.Response, conflict: type[ExecplainError] = ConflictError) -> ExecplainError:
    """The project's error for a 4xx (or final 5xx) answer, naming the server's field."""
    status = response.status_code
    try:
        detail = response.json().get("detail")
    except (ValueError, AttributeError):
        detail = None
    if not isinstance(detail, dict):
        detail = {"message": str(detail) if detail is not None else (response.text[:500] or response.reason_phrase)}
    message, field, code = str(detail.get("message", "")), detail.get("field"), detail.get("code")
    if status in (400, 413, 422):
        return InputError(message, field=field)
    if status in (401, 403):
        return AuthError(message, field=field, status=status, code=code)
    if status == 404:
        return NotFoundError(message, field=field, status=status, code=code)
    if status == 409:
        if code == "sampling_failed":
            return SamplingError(message, by_literal=detail.get("by_literal"), candidates=int(detail.get("candidates") or 0))
        if code == "mode_not_learned":
            return ModeNotLearnedError(message, field=field)
        if conflict is ConflictError:
            return ConflictError(message, field=field, status=status, code=code)
        return conflict(message, field=field)
    return ServiceError(f"HTTP {status}: {message}", field=field, status=status, code=code)


def _listing(key: str, item: type[T]) -> Callable[[Any], Page[T]]:
    def page(data: Any) -> Page[T]:
        return Page(tuple(decode(item, x) for x in data.get(key, ())), data.get("total"), data.get("next_cursor"))

    return page


def _as_list(parameters: Mapping[str, Any] | Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return [parameters] if isinstance(parameters, Mapping) else list(parameters)


def _check_deadline(value: float | None, field: str) -> float | None:
    if value is not None and not value > 0:
        raise InputError(f"Client: {field} must be > 0 seconds (or None: no deadline), got {value!r}", field=field)
    return value


@dataclass(frozen=True)
class SamplerOptions:
    """How the server samples: ``method`` (``guided``, ``r_plus``, ``r_minus``) with tau, guided's
    ranking options and the severe-risk bound (None: the server's default), the REST body's names."""

    method: str | None = None
    tau: float | None = None
    robust_step: float | None = None
    within_data: bool | None = None
    max_severe_risk: float | None = None

    def body(self) -> dict[str, Any]:
        """The request body's fields that were given."""
        return _given(**dataclasses.asdict(self))


def _given(**values: Any) -> dict[str, Any]:
    """The keyword arguments that were given (None: the server's default)."""
    return {k: v for k, v in values.items() if v is not None}


class Client:
    """The execplain REST service at ``base_url``.

    ``deadline_s`` (seconds, default 10; None: none) bounds a whole call, every attempt and wait
    included, and every verb takes its own ``deadline_s`` (None there: the client's); ``timeout``
    (default: what the deadline leaves; 30 s without one) bounds each attempt's connect, write
    and read, never beyond what the deadline leaves; a call makes at most
    ``1 + retries`` attempts, waiting ``backoff_s * 2**n`` (at most ``max_backoff_s``, with jitter
    from ``rng``) between them, and tells ``on_retry`` before each wait. ``api_key`` goes in
    ``X-API-Key`` (the service asks for it on writes where it is set).
    """

    def __init__(
        self,
        base_url: str,
        api_key: str | None = None,
        timeout: float | None = None,
        *,
        deadline_s: float | None = DEFAULT_DEADLINE_S,
        retries: int = 4,
        backoff_s: float = 0.2,
        max_backoff_s: float = 5.0,
        rng: random.Random | None = None,
        transport: httpx.BaseTransport | None = None,
        sleep: Callable[[float], None] = time.sleep,
        on_retry: Callable[[Retry], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if retries < 0:
            raise InputError(f"Client: retries must be >= 0, got {retries!r}", field="retries")
        if timeout is not None and not timeout > 0:
            raise InputError(f"Client: timeout must be > 0 seconds (or None), got {timeout!r}", field="timeout")
        _check_deadline(deadline_s, "deadline_s")
        self.base_url, self.timeout, self.retries = base_url.rstrip("/"), timeout, retries
        self.deadline_s = deadline_s
        self._on_retry, self._clock = on_retry, clock
        self.backoff_s, self.max_backoff_s = backoff_s, max_backoff_s
        self._rng, self._sleep = rng or random.Random(), sleep
        headers = {"Accept": "application/json", "User-Agent": "execplain-client"}
        if api_key:
            headers["X-API-Key"] = api_key
        self._http = httpx.Client(base_url=self.base_url, timeout=timeout or _NO_DEADLINE_TIMEOUT_S, headers=headers, transport=transport)

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    # --- the verbs -------------------------------------------------------------------------

    def sample(
        self,
        model_id: int,
        context: Mapping[str, Any],
        count: int = 1,
        *,
        sampler: SamplerOptions | None = None,
        seed: int | None = None,
        explain: bool = False,
        include_rejected: bool = False,
        idempotency_key: str | None = None,
        deadline_s: float | None = None,
    ) -> SampleResult:
        """Sample execution parameters by ``sampler`` (default: the server's guided): the returned
        samples are stored server-side, the rejected candidates too with ``include_rejected``."""
        body = {"context": context, "count": count, **_given(seed=seed), **(sampler or SamplerOptions()).body()}
        if explain:
            body["explain"] = True
        if include_rejected:
            body["include_rejected"] = True
        return self._run(
            _Call(
                "POST",
                f"/v1/models/{int(model_id)}/sample",
                lambda d: decode(SampleResult, d),
                body,
                write=True,
                idempotency_key=idempotency_key,
                deadline_s=deadline_s,
            )
        )

    def why(self, sample_id: int, *, deadline_s: float | None = None) -> SampleWhy:
        """Why a stored sample was accepted or rejected."""
        return self._run(_Call("GET", f"/v1/samples/{int(sample_id)}/why", lambda d: decode(SampleWhy, d), deadline_s=deadline_s))

    def explain(
        self,
        model_id: int,
        context: Mapping[str, Any],
        parameters: Mapping[str, Any],
        *,
        tau: float | None = None,
        max_severe_risk: float | None = None,
        deadline_s: float | None = None,
    ) -> Explanation:
        """Why the model's preconditions accept or reject ``parameters`` in ``context`` (and, where
        the model has a severity model, whether the severe risk stays within ``max_severe_risk``)."""
        body = {"context": context, "parameters": parameters, **_given(tau=tau, max_severe_risk=max_severe_risk)}
        return self._run(
            _Call("POST", f"/v1/models/{int(model_id)}/explain", lambda d: decode(Explanation, d), body, deadline_s=deadline_s)
        )

    def diagnose(
        self,
        model_id: int,
        context: Mapping[str, Any],
        parameters: Mapping[str, Any],
        *,
        severity: str | None = None,
        seed: int | None = None,
        deadline_s: float | None = None,
    ) -> Diagnosis:
        """Diagnose a failed execution (``severity``: failure or severe) and suggest a correction."""
        body: dict[str, Any] = {"context": context, "parameters": parameters, **_given(seed=seed)}
        if severity is not None:
            body["outcome"] = {"success": False, "severity": severity}
        return self._run(_Call("POST", f"/v1/models/{int(model_id)}/diagnose", lambda d: decode(Diagnosis, d), body, deadline_s=deadline_s))

    def predict(
        self,
        model_id: int,
        context: Mapping[str, Any],
        parameters: Mapping[str, Any] | Sequence[Mapping[str, Any]],
        *,
        deadline_s: float | None = None,
    ) -> tuple[Prediction, ...]:
        """F's predicted success (mean, std) for one parameter set or several."""
        body = {"context": context, "parameters": _as_list(parameters)}
        return self._run(
            _Call(
                "POST",
                f"/v1/models/{int(model_id)}/predict",
                lambda d: tuple(decode(Prediction, p) for p in d["predictions"]),
                body,
                deadline_s=deadline_s,
            )
        )

    def record(
        self,
        experiences: Mapping[str, Any] | Iterable[Mapping[str, Any]],
        *,
        idempotency_key: str | None = None,
        deadline_s: float | None = None,
    ) -> tuple[int, ...]:
        """Store experiences (all or none); returns their ids in order."""
        records = [experiences] if isinstance(experiences, Mapping) else list(experiences)
        return self._run(
            _Call(
                "POST",
                "/v1/experiences",
                lambda d: decode(ExperienceIds, d).ids,
                {"experiences": records},
                write=True,
                idempotency_key=idempotency_key,
                deadline_s=deadline_s,
            )
        )

    def learn(
        self,
        action: str,
        object: str | None = None,
        *,
        entropy_threshold: float | None = None,
        noise: float | None = None,
        seed: int | None = None,
        idempotency_key: str | None = None,
        deadline_s: float | None = None,
    ) -> Model:
        """Learn a new model version from the stored experiences (a 409 is a LearningError)."""
        body = {"action": action, **_given(object=object, entropy_threshold=entropy_threshold, noise=noise, seed=seed)}
        return self._run(
            _Call(
                "POST",
                "/v1/models",
                lambda d: decode(Model, d),
                body,
                write=True,
                conflict=LearningError,
                idempotency_key=idempotency_key,
                deadline_s=deadline_s,
            )
        )

    def models(
        self,
        action: str | None = None,
        object: str | None = None,
        *,
        limit: int | None = None,
        offset: int | None = None,
        cursor: str | None = None,
        deadline_s: float | None = None,
    ) -> Page[Model]:
        """One page of model versions in id order (``next_cursor`` where the server pages by cursor)."""
        params = _given(action=action, object=object, limit=limit, offset=offset, cursor=cursor)
        return self._run(_Call("GET", "/v1/models", _listing("models", Model), params=params, deadline_s=deadline_s))

    def model(self, model_id: int, *, deadline_s: float | None = None) -> Model:
        """One model version with its preconditions per mode."""
        return self._run(_Call("GET", f"/v1/models/{int(model_id)}", lambda d: decode(Model, d), deadline_s=deadline_s))

    def health(self, *, deadline_s: float | None = None) -> dict[str, Any]:
        """The service's /health answer (status, version, counts)."""
        return self._run(_Call("GET", "/health", dict, deadline_s=deadline_s))

    # --- the transport ---------------------------------------------------------------------

    def _run(self, call: _Call[T]) -> T:
        deadline_s = self.deadline_s if call.deadline_s is None else _check_deadline(call.deadline_s, "deadline_s")
        start = self._clock()
        ends = None if deadline_s is None or math.isinf(deadline_s) else start + deadline_s
        headers = {}
        content = None
        if call.body is not None:
            bad = find_non_finite(call.body)
            if bad is not None:
                raise InputError("must be a finite number (NaN and infinity have no JSON spelling)", field=bad)
            content = _json_bytes(call.body)
            headers["Content-Type"] = "application/json"
        if call.write:
            headers[IDEMPOTENCY_HEADER] = call.idempotency_key or str(uuid.uuid4())
        why, made = "", 0
        for attempt in range(self.retries + 1):
            left = None if ends is None else ends - self._clock()
            if left is not None and left <= 0:
                break
            made += 1
            if left is None:
                timeout = self.timeout or _NO_DEADLINE_TIMEOUT_S
            else:
                timeout = min(self.timeout, left) if self.timeout else left
            try:
                response = self._http.request(call.method, call.path, content=content, params=call.params, headers=headers, timeout=timeout)
            except httpx.TransportError as exc:
                why = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                if attempt == self.retries and (ends is None or self._clock() < ends):
                    raise ServiceError(
                        f"{call.method} {call.path}: no answer from {self.base_url} after {attempt + 1} attempts ({why})"
                    ) from exc
                if not self._wait(call, attempt, why, None, ends):
                    break
                continue
            if response.status_code < 400:
                return call.decode(response.json())
            if response.status_code in RETRY_STATUSES and attempt < self.retries:
                why = f"HTTP {response.status_code}"
                if not self._wait(call, attempt, why, response.headers.get("retry-after"), ends):
                    break
                continue
            raise error_from_response(response, call.conflict)
        raise DeadlineExceeded(
            f"{call.method} {call.path}: no answer from {self.base_url} within the deadline of {deadline_s:g} s "
            f"after {made} attempt(s){f' (last: {why})' if why else ''}",
            attempts=made,
        )

    def _wait(self, call: _Call[Any], attempt: int, why: str, retry_after: str | None, ends: float | None) -> bool:
        """Wait before the next attempt (told to ``on_retry``); False where the deadline leaves no time for one."""
        wait = self._backoff(attempt, retry_after)
        left = None if ends is None else ends - self._clock()
        if left is not None and wait >= left:
            return False
        if self._on_retry is not None:
            self._on_retry(Retry(call.method, call.path, attempt + 1, why, wait, left))
        self._sleep(wait)
        return True

    def _backoff(self, attempt: int, retry_after: str | None) -> float:
        """Seconds before the next attempt: the server's Retry-After (delta-seconds, capped), or
        exponential backoff with full jitter."""
        if retry_after is not None:
            try:
                return min(max(0.0, float(retry_after)), max(self.max_backoff_s, 30.0))
            except ValueError:
                pass  # an HTTP date: fall back to our own backoff
        return self._rng.uniform(0.5, 1.0) * min(self.max_backoff_s, self.backoff_s * 2**attempt)
