"""The one error type for a user's mistake (a bad file, flag, value or directory): ``feaso``'s
``main`` catches it once and prints it as ``feaso CMD: error: MESSAGE``, exit code 2. Every
module's own error (``ConfigError``, ``RunError``, ``StrategyFileError``, ...) derives from it."""


class UserError(ValueError):
    """Something the user gave cannot be used; the message is one line naming it."""
