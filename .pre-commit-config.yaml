# The checks CI runs (.ci/run), before each commit: `.venv/bin/pre-commit install` once.
# Local hooks with the project's own pinned tools from .venv (`make setup`): no hook
# repositories are fetched, and the versions are those of constraints.txt.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check
        language: system
        types: [python]
        files: ^(tubeclimb|tests|bench)/
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check
        language: system
        types: [python]
        files: ^(tubeclimb|tests|bench)/
      - id: mypy
        name: mypy tubeclimb
        # The whole package at once (settings in pyproject.toml), not the staged files alone:
        # a change in one module can break the types of another.
        entry: .venv/bin/mypy tubeclimb
        language: system
        types: [python]
        pass_filenames: false
