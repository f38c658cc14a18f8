"""The CLI's one error for a user's mistake."""

import click


class BadInput(click.ClickException):
    """A user's mistake: one message, exit status 2, no traceback."""

    exit_code = 2
