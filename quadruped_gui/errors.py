"""The one exception type that user-facing code turns into a clear message, and the
message for an unknown key that every file reader gives."""

import difflib


class InputError(ValueError):
    """Bad user input: a malformed file, an impossible timing, an invalid model.

    The message names the offending key or field and says what is wrong, so the
    command line and the GUI can show it as it is, without a traceback.
    """


def unknown_key_message(path: str, key: str, known) -> str:
    """``final.positon: unknown key (did you mean final.position?)``, or the list of the
    known keys when none is near; ``path`` is the prefix of the key (``"final."``)."""
    known = [str(k) for k in known]
    near = difflib.get_close_matches(str(key), known, n=1)
    if near:
        return f"{path}{key}: unknown key (did you mean {path}{near[0]}?)"
    return f"{path}{key}: unknown key (expected one of {', '.join(known)})"


def refuse_unknown_keys(d: dict, known, path: str = "") -> None:
    """``InputError`` for the first key of ``d`` not in ``known`` (``path``: its prefix)."""
    known = list(known)
    for key in d:
        if key not in known:
            raise InputError(unknown_key_message(path, key, known))
