"""Errors that are the user's to fix: the CLI prints them as one line each and exits 2."""


class UserError(Exception):
    """A mistake in the user's input (config, study file, command line).

    ``problems`` holds one line per problem; the CLI prints them without a traceback.
    """

    def __init__(self, problems: str | list[str]):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("\n".join(self.problems))


class PluginError(Exception):
    """A broken plugin distribution: duplicate names, an entry point that fails to import."""
