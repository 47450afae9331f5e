"""The exception types the CLI turns into a one-line message and exit status 2."""


class RsmInputError(ValueError):
    """Bad input from a user: a file, a column, an option value. The message is one line."""


class ExtensionError(RsmInputError):
    """A module of an extension point (a design type, a report section, a command, ...) that is not
    what its registry needs: it cannot be imported, lacks a required name, or repeats another's.
    The message is one line naming the module's file (rsm.registry); the CLI reports it as bad input."""
