"""Helpers shared by the test modules (imported as ``helpers``: tests/ is on pytest's
``pythonpath``, pyproject.toml): scratch Snakemake runs (``helpers.workflow``), the
bad-input corpus (``helpers.corpus``) and the headless-browser checker
(``helpers.browser``)."""
