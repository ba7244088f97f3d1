"""Service settings, read once from the environment (``EXECPLAIN_*``) by pydantic-settings."""
from __future__ import annotations

from functools import lru_cache

from pydantic import Field, SecretStr
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["Settings", "get_settings"]


class Settings(BaseSettings):
    """Everything the REST service can be configured with; one environment variable per field."""

    model_config = SettingsConfigDict(env_prefix="EXECPLAIN_", env_file=None, extra="ignore")

    database_url: str = Field("sqlite:///./execplain.db", description="SQLAlchemy URL: a SQLite file (default, in the working directory) or postgresql+psycopg://...")
    api_key: SecretStr | None = Field(None, description="when set, every write (POST) needs the header X-API-Key (or Authorization: Bearer)")
    read_key_required: bool = Field(False, description="also require the key for reads (GET)")
    max_body_bytes: int = Field(8 * 1024 * 1024, ge=1, description="request bodies above this are answered 413")
    sim_workers: int = Field(1, ge=1, description="worker processes for PyBullet episodes and experiments")
    model_cache_size: int = Field(32, ge=1, description="loaded models kept in memory (LRU)")
    max_stored_rejections: int = Field(1000, ge=0, description="rejected candidates stored per sample request")
    seed_on_start: bool = Field(True, description="load the shipped seed models and experiences into an empty database")
    prepare_on_start: bool = Field(True, description="create tables, fail interrupted jobs and seed at app start-up (execplain serve does it once, before starting its workers, and sets this false for them)")
    health_ttl_s: float = Field(1.0, ge=0.0, description="GET /health recounts models and experiences at most this often (at once after this process writes)")
    seed_dir: str | None = Field(None, description="folder with experiences.jsonl and models/*.json (default: the packaged service/seed_data)")
    cors_origins: list[str] = Field(default_factory=list, description="allowed CORS origins (JSON list); empty = CORS off")
    log_level: str = Field("info", description="log level of the execplain loggers")
    learn_every_n: int = Field(0, ge=0, description="background learning: a new model version every N experiences stored since a version (0 = off)")
    learn_every_s: float = Field(0.0, ge=0, description="background learning: a new version T seconds after the last if experiences arrived (0 = off)")
    learn_poll_s: float = Field(5.0, gt=0, description="how often the background learner looks for new experiences")
    refit_growth: float = Field(2.0, gt=1, description="relearn F's hyperparameters from all experiences once the data grew by this factor")


@lru_cache
def get_settings() -> Settings:
    """The process's settings (cached; tests build their own Settings and pass them to create_app)."""
    return Settings()
