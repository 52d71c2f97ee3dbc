"""What a job says when it cannot start: each caller turns these into its own words and status."""

from __future__ import annotations

from ..language import Diagnostic


class InputError(Exception):
    """A file or an option given to the job cannot be used (the command line's exit status 2)."""


class ModelErrors(Exception):
    """The model file (`shown` as the user named it) has errors: `errors`, to be reported as
    `dcml check` reports them."""

    def __init__(self, shown: str, errors: tuple[Diagnostic, ...]) -> None:
        super().__init__(f"{shown}: {len(errors)} errors")
        self.shown, self.errors = shown, errors
