# The checks CI runs (tests/project/test_quality.py), before each commit: `pre-commit install` once in
# the development environment, installed editable (`pip install -e ".[test]"`, so that
# lint-imports reads the working tree's package). The settings are pyproject.toml's.
# Pins: ruff's is the version the [test] extra installs today (`ruff --version`); bump them
# together.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.8
    hooks:
      - id: ruff-check
        args: [--fix]
      - id: ruff-format
  - repo: https://github.com/codespell-project/codespell
    rev: v2.4.3
    hooks:
      - id: codespell
        # [tool.codespell] is read from pyproject.toml (tomllib from Python 3.11, tomli before).
        additional_dependencies: [tomli]
  - repo: local
    hooks:
      # The layers (pyproject.toml [tool.importlinter]): the whole package, not the files staged.
      - id: lint-imports
        name: lint-imports
        entry: lint-imports
        language: system
        types: [python]
        pass_filenames: false
