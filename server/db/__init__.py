"""Persistence: ORM models, engines with SQLite pragmas, Alembic migrations, the compact curve store."""
