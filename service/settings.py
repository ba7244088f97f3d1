"""Service settings, read once from the environment (``EXECPLAIN_*``) by pydantic-settings."""

from __future__ import annotations

from functools import lru_cache

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["Settings", "get_settings"]


class Settings(BaseSettings):
    """Everything the REST service can be configured with; one environment variable per field."""

    model_config = SettingsConfigDict(env_prefix="EXECPLAIN_", env_file=None, extra="ignore")

    database_url: str = Field(
        "sqlite:///./execplain.db",
        description="SQLAlchemy URL: a SQLite file (default, in the working directory) or postgresql+psycopg://...",
    )
    api_key: SecretStr | None = Field(
        None, description="when set, every write (POST, PUT, DELETE) needs the header X-API-Key (or Authorization: Bearer); printable ASCII"
    )
    read_key_required: bool = Field(False, description="also require the key for reads (GET)")
    max_body_bytes: int = Field(8 * 1024 * 1024, ge=1, description="request bodies above this are answered 413")
    sim_workers: int = Field(1, ge=1, description="worker processes for PyBullet episodes and experiments")
    model_cache_size: int = Field(32, ge=1, description="loaded models kept in memory (LRU)")
    max_stored_rejections: int = Field(1000, ge=0, description="rejected candidates stored per sample request")
    seed_on_start: bool = Field(True, description="load the shipped seed models and experiences into an empty database")
    prepare_on_start: bool = Field(
        True,
        description="create tables, fail interrupted jobs and seed at app start-up (execplain serve does it once, before starting its workers, and sets this false for them)",
    )
    health_ttl_s: float = Field(
        1.0, ge=0.0, description="GET /health recounts models and experiences at most this often (at once after this process writes)"
    )
    seed_dir: str | None = Field(
        None, description="folder with experiences.jsonl and models/*.json (default: the packaged service/seed_data)"
    )
    cors_origins: list[str] = Field(default_factory=list, description="allowed CORS origins (JSON list); empty = CORS off")
    log_level: str = Field("info", description="log level of the execplain loggers")
    learn_every_n: int = Field(
        0, ge=0, description="background learning: a new model version every N experiences stored since a version (0 = off)"
    )
    learn_every_s: float = Field(
        0.0, ge=0, description="background learning: a new version T seconds after the last if experiences arrived (0 = off)"
    )
    learn_poll_s: float = Field(5.0, gt=0, description="how often the background learner looks for new experiences")
    refit_growth: float = Field(2.0, gt=1, description="relearn F's hyperparameters from all experiences once the data grew by this factor")
    # limits on the work one client can cause (docs/security.md lists each with its answer)
    max_json_depth: int = Field(
        32, ge=1, le=200, description="free-form JSON stored as given (an experience's diagnostics) nests at most this deep (else 422)"
    )
    max_json_bytes: int = Field(
        64 * 1024,
        ge=1,
        description="free-form JSON stored as given (an experience's diagnostics) takes at most this many bytes as JSON (else 422)",
    )
    max_actions: int = Field(256, ge=0, description="actions registered through the API (POST /v1/actions; else 429)")
    max_listing_bytes: int = Field(
        4 * 1024 * 1024,
        ge=1,
        description="a listing page (experiences, models, actions) stops after about this many bytes of rows and gives a cursor for the rest",
    )
    max_open_jobs: int = Field(8, ge=1, description="background jobs queued or running on this database (else 429 with Retry-After)")
    body_timeout_s: float = Field(
        15.0, gt=0, description="a request body must arrive in full within this many seconds (else 408 and the connection closes)"
    )
    max_header_count: int = Field(100, ge=1, description="header fields a request may have (else 431)")
    max_header_bytes: int = Field(
        16 * 1024, ge=1024, description="bytes of a request's line and headers together (else 400 and the connection closes)"
    )
    header_timeout_s: float = Field(
        10.0, gt=0, description="a request's line and headers must arrive in full within this many seconds (else the connection closes)"
    )
    keep_alive_s: int = Field(5, ge=1, description="an idle keep-alive connection closes after this many seconds")
    max_waiting_learns: int = Field(
        4,
        ge=0,
        description="learns of one action and object waiting behind the one running (across worker processes; else 409 with Retry-After)",
    )

    @field_validator("api_key")
    @classmethod
    def _key_matchable(cls, key: SecretStr | None) -> SecretStr | None:
        """A key must be one a client can send in a header: printable ASCII without surrounding
        spaces (HTTP gives header values as latin-1 with the spaces stripped, so any other key
        could never match and every write would be 401); an empty key is no key."""
        if key is None or key.get_secret_value() == "":
            return None
        value = key.get_secret_value()
        bad = next((i for i, ch in enumerate(value) if not " " <= ch <= "~"), None)
        if bad is not None:
            raise ValueError(
                f"the API key must be printable ASCII (character {bad} is not, e.g. a letter with an accent or a control "
                "character); an HTTP header cannot carry it, so no client could ever match it"
            )
        if value != value.strip():
            raise ValueError("the API key must not begin or end with a space (HTTP strips them from a header, so no client could match it)")
        return key


@lru_cache
def get_settings() -> Settings:
    """The process's settings (cached; tests build their own Settings and pass them to create_app)."""
    return Settings()
