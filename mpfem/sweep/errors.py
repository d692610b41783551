"""The sweep's error type."""


class SweepError(ValueError):
    """A sweep file or specification that cannot be run (named in the message)."""
