"""sphlab's exceptions: the user's mistakes (one line each, exit 2), broken plugins (exit 3), and
the end of an unstable run (a result, not an error: status 'unstable' with its reason)."""


class UserError(Exception):
    """A mistake in the user's input (config, study file, command line).

    ``problems`` holds one line per problem; the CLI prints them without a traceback.
    """

    def __init__(self, problems: str | list[str]):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("\n".join(self.problems))


class PluginError(Exception):
    """A broken plugin distribution: duplicate names, an entry point that fails to import."""


class Unstable(Exception):
    """Raised inside a run to end it with status 'unstable'; the message is the reason a study
    tabulates."""
