# pre-commit (https://pre-commit.com): `pre-commit install` once, then these run on every commit.
# Local hooks with the tools of the project's own environment (pip install -e ".[test]"), so the
# versions are the ones .ci/run uses and nothing is fetched.
repos:
  - repo: local
    hooks:
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: ruff
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: mypy
        name: mypy (synth)
        entry: mypy
        language: system
        pass_filenames: false
        files: ^synth/
      - id: lint-imports
        name: import-linter (the layers)
        entry: lint-imports --no-cache
        language: system
        pass_filenames: false
        files: ^synth/
