"""Errors raised on bad input: each names the file, the place in it, and the problem."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input data or configuration.

    The message reads ``<file>[:<where>]: <problem>`` so that a user can go straight to
    the offending row, column or key.
    """

    def __init__(self, source, problem: str, where: str | None = None):
        self.source = str(source)
        self.where = where
        self.problem = problem
        location = f"{self.source}:{where}" if where else self.source
        super().__init__(f"{location}: {problem}")
