"""The one exception type that user-facing code turns into a clear message."""


class InputError(ValueError):
    """Bad user input: a malformed file, an impossible timing, an invalid model.

    The message names the offending key or field and says what is wrong, so the
    command line and the GUI can show it as it is, without a traceback.
    """
