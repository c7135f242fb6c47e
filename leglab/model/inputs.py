"""The text a user types: ``--set`` items, TOML files, command-line numbers and paths, read into values
or refused with a :class:`~leglab.errors.ConfigError` that names the field, shows the value (cut when
long) and says what is allowed, with the nearest allowed name for a misspelt one.
"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from pathlib import Path
from typing import Any, Iterable

from leglab.errors import ConfigError

SHOWN_CHARS = 60  # a value is echoed in a message up to this many characters (a 10 MB --set stays readable)
NAME_MAX = 255  # bytes in one path component (Linux)
PATH_MAX = 4096  # bytes in a whole path (Linux, the terminating NUL included)


def shown(value: Any, quote: bool = True) -> str:
    """``value`` as a message shows it: repr (or str with ``quote=False``), cut to SHOWN_CHARS with its length."""
    try:
        text = repr(value) if quote and isinstance(value, str) else str(value)
    except ValueError:  # an integer of more digits than Python converts (sys.get_int_max_str_digits)
        return f"an integer of about {int(value.bit_length() * 0.30103)} digits"
    if len(text) <= SHOWN_CHARS:
        return text
    return f"{text[:SHOWN_CHARS]}... ({len(text)} characters)"


def suggestion(name: str, allowed: Iterable[str]) -> str:
    """" (did you mean plan.phi10_deg?)" for the nearest allowed name, or "".

    A name cut short (plan.phi10) gets the shortest allowed name it begins; else difflib's closest, the
    part after the section compared within the same section (leg.mass is not near leg.m).
    """
    if len(name) > 4 * SHOWN_CHARS:
        return ""  # a huge name is no misspelling (and difflib would take long on it)
    allowed = list(allowed)
    sec, _, tail = name.rpartition(".")
    if len(tail) >= 3:
        longer = sorted((a for a in allowed if a.startswith(name) and a != name), key=len)
        if longer:
            return f" (did you mean {longer[0]}?)"
    same = {a.rpartition(".")[2]: a for a in allowed if a.rpartition(".")[0] == sec}
    near = difflib.get_close_matches(tail, list(same), n=1, cutoff=0.6)
    return f" (did you mean {same[near[0]]}?)" if near else ""


def check_path_length(path: str | Path, option: str) -> None:
    """ConfigError for a path the file system cannot hold (Linux ENAMETOOLONG), named by ``option``."""
    text = os.fsencode(str(path))
    if len(text) >= PATH_MAX:
        raise ConfigError(f"{option} '{path}': a path of {len(text)} bytes; allowed: under {PATH_MAX} bytes")
    for part in Path(os.fsdecode(text)).parts:
        n = len(os.fsencode(part))
        if n > NAME_MAX:
            raise ConfigError(f"{option} '{path}': the name {shown(part)} has {n} bytes; allowed: at most "
                              f"{NAME_MAX} bytes a name")


def parse_set(item: str) -> tuple[str, str, Any]:
    """Parse one ``section.key=value`` override; the value is read as TOML, else as a string."""
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise ConfigError(f"--set {shown(item)}: malformed; allowed: section.key=value (e.g. leg.m=2.5)")
    lhs, rhs = item.split("=", 1)
    sec, key = lhs.strip().split(".", 1)
    rhs = rhs.strip()
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs  # a bare word such as `linear`
    except RecursionError:
        raise ConfigError(f"--set {shown(item)}: the value nests too deeply; allowed: a number, a word or a list of "
                          "numbers") from None
    except ValueError:  # an integer of more than 4300 digits
        raise ConfigError(f"--set {shown(item)}: the value has too many digits; allowed: a number within its key's "
                          "range") from None
    return sec, key, value


def read_config(config: str | Path) -> dict[str, Any]:
    """The TOML file ``config`` as a dict; ConfigError saying what the path is and what is wrong with it."""
    allowed = "allowed: a path to a UTF-8 TOML file"
    if str(config) == "":
        raise ConfigError(f"--config '': an empty path; {allowed}")
    check_path_length(config, "--config")
    path = Path(config)
    try:
        if not path.exists():
            raise ConfigError(f"config file '{path}' not found; {allowed}")
        if path.is_dir():
            raise ConfigError(f"config file '{path}' is a folder, not a file; {allowed}")
        if not path.is_file():
            raise ConfigError(f"config file '{path}' is not a regular file (a device, pipe or socket); {allowed}")
        data = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"config file '{path}' cannot be read ({exc.strerror}); {allowed}") from None
    if data.startswith(b"\xef\xbb\xbf"):
        raise ConfigError(f"config file '{path}' starts with a UTF-8 byte-order mark (BOM), which TOML does not allow; "
                          f"{allowed} without a BOM (re-save it as plain UTF-8)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"config file '{path}' is not UTF-8 text (byte {exc.start}: {exc.reason}); {allowed}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file '{path}' is not valid TOML: {exc}") from None
    except ValueError:  # an integer of more than 4300 digits
        raise ConfigError(f"config file '{path}' has an integer of too many digits; allowed: numbers within their "
                          "keys' ranges") from None
    except RecursionError:
        raise ConfigError(f"config file '{path}' nests its tables or arrays too deeply for the TOML reader; allowed: "
                          "a parameter file of sections with keys (at most a list of numbers as a value)") from None


def finite_number(text: str, context: str, allowed: str) -> float:
    """float(text), or a ConfigError "{context} {text!r} is not a number; allowed: {allowed}" (or
    "is not finite") for a command-line bound or value."""
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"{context} {shown(text)} is not a number; allowed: {allowed}") from None
    if not math.isfinite(v):
        raise ConfigError(f"{context} {shown(text)} is not finite; allowed: finite numbers")
    return v
