"""Errors that are the user's to fix: reported as one line, never as a traceback."""


class UserError(Exception):
    """A problem with the user's input (config, scenario, file); the message says what to fix."""


class ConfigError(UserError):
    """A config value outside what is allowed."""

    def __init__(self, key: str, expected: str, got: object) -> None:
        super().__init__(f"{key}: expected {expected}, got {got!r}")
        self.key = key


class ScenarioError(UserError):
    """A scenario that cannot be built (e.g. obstacles that cannot be placed)."""
