"""A small INI reader that remembers line numbers, with the same syntax as common/src/config.c.

Syntax: [section], key = value, full-line comments starting with # or ;, inline comments after
whitespace. A key appears once per section, a section once per file. Errors are IniError with
a message naming the file and the line ("config/system.ini:12: [process.plant] restart: ...").
"""


class IniError(Exception):
    """A configuration error; str() names file, line, section and key where known."""


class Value(str):
    """A value as text, with the line it came from."""

    def __new__(cls, text, line):
        v = super().__new__(cls, text)
        v.line = line
        return v


class Section:
    """The keys of one section, in file order. items are Value (str with .line)."""

    def __init__(self, path, name, line):
        self.path, self.name, self.line = path, name, line
        self.items = {}

    def error(self, key, why):
        """An IniError naming this section's file, the key's line (or the section's) and key."""
        line = self.items[key].line if key in self.items else self.line
        where = f"[{self.name}] {key}: " if key else f"[{self.name}]: "
        return IniError(f"{self.path}:{line}: {where}{why}")


def parse(text, path="<text>"):
    """Parses INI text. Returns a dict section name -> Section, in file order.
    Raises IniError on a line that is not a section, a key = value or a comment, on a key
    outside a section, and on a repeated section or key."""
    sections = {}
    cur = None
    for n, raw in enumerate(text.splitlines(), 1):
        s = raw.strip()
        if not s or s[0] in "#;":
            continue
        s = _strip_inline_comment(s)
        if s.startswith("["):
            if not s.endswith("]") or len(s) < 3:
                raise IniError(f"{path}:{n}: malformed section header '{raw.strip()}'")
            name = s[1:-1].strip()
            if name in sections:
                raise IniError(f"{path}:{n}: section [{name}] appears twice "
                               f"(first at line {sections[name].line})")
            cur = sections[name] = Section(path, name, n)
            continue
        if "=" not in s:
            raise IniError(f"{path}:{n}: expected 'key = value', got '{raw.strip()}'")
        key, value = (x.strip() for x in s.split("=", 1))
        if not key:
            raise IniError(f"{path}:{n}: empty key")
        if cur is None:
            raise IniError(f"{path}:{n}: key '{key}' before any [section]")
        if key in cur.items:
            raise IniError(f"{path}:{n}: [{cur.name}] {key}: given twice "
                           f"(first at line {cur.items[key].line})")
        cur.items[key] = Value(value, n)
    return sections


def load(path):
    """Reads and parses a file. Raises IniError if it cannot be read or parsed."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as e:
        raise IniError(f"{path}: cannot read: {e}") from None
    return parse(text, path)


def _strip_inline_comment(s):
    for i in range(1, len(s)):
        if s[i] in "#;" and s[i - 1].isspace():
            return s[:i].rstrip()
    return s


# Typed getters: each raises the section's IniError naming the key on a bad value.

def get_str(sec, key, default):
    return str(sec.items[key]) if key in sec.items else default


def get_float(sec, key, default, lo=None, hi=None):
    if key not in sec.items:
        return default
    try:
        v = float(sec.items[key])
    except ValueError:
        raise sec.error(key, f"'{sec.items[key]}' is not a number") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise sec.error(key, f"'{sec.items[key]}' is not finite")
    if lo is not None and v < lo:
        raise sec.error(key, f"{v:g} is below the minimum {lo:g}")
    if hi is not None and v > hi:
        raise sec.error(key, f"{v:g} is above the maximum {hi:g}")
    return v


def get_int(sec, key, default, lo=None, hi=None):
    if key not in sec.items:
        return default
    try:
        v = int(sec.items[key], 10)
    except ValueError:
        raise sec.error(key, f"'{sec.items[key]}' is not an integer") from None
    if lo is not None and v < lo:
        raise sec.error(key, f"{v} is below the minimum {lo}")
    if hi is not None and v > hi:
        raise sec.error(key, f"{v} is above the maximum {hi}")
    return v


_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


def get_bool(sec, key, default):
    if key not in sec.items:
        return default
    t = sec.items[key].lower()
    if t in _TRUE:
        return True
    if t in _FALSE:
        return False
    raise sec.error(key, f"'{sec.items[key]}' is not a boolean (true/false/yes/no/on/off/1/0)")


def get_choice(sec, key, default, choices):
    if key not in sec.items:
        return default
    t = str(sec.items[key])
    if t not in choices:
        raise sec.error(key, f"'{t}' is not one of {', '.join(choices)}")
    return t


def check_keys(sec, known):
    """Raises the section's IniError on the first key not in known."""
    for key in sec.items:
        if key not in known:
            raise sec.error(key, f"unknown key (known: {', '.join(sorted(known))})")
