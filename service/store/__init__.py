"""Persistence of the REST service: SQLAlchemy 2.0 tables and the queries on them."""

from .db import Database
from .learn_queue import LearnTicketRow  # registers the table with Base before create_all
from .tables import ActionRow, Base, ExperienceRow, IdempotencyRow, JobRow, ModelRow, SampleRow
from .transfer import TransferOutcomeRow  # registers the table with Base before create_all

__all__ = [
    "Database",
    "Base",
    "ActionRow",
    "ExperienceRow",
    "ModelRow",
    "SampleRow",
    "JobRow",
    "IdempotencyRow",
    "TransferOutcomeRow",
    "LearnTicketRow",
]
