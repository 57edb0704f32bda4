"""Column names as the reader compares them: without units in brackets, cut into words.

    bare("Acc_X [m/s^2]")            -> "accx"
    name_unit("x_mean (g)")          -> "g"
    words("field.magnetic_field.x")  -> ["field", "magnetic", "field", "x"]
    words("magX"), words("AccX")     -> ["mag", "x"], ["acc", "x"]
"""

from __future__ import annotations

import re
from typing import List, Optional

__all__ = ["bare", "name_unit", "words"]

_UNIT = re.compile(r"[\[(<{].*?[\])>}]")
_WORD = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z\u00b5]+|[0-9]+")


def bare(name: str) -> str:
    """'Acc_X [m/s^2]' -> 'accx': lower case, no units in brackets, letters and digits only."""
    return re.sub(r"[^0-9a-z\u00b5]", "", _UNIT.sub("", name).casefold())


def name_unit(name: str) -> Optional[str]:
    """The unit in brackets of a name ('t [ms]' -> 'ms'), lower case, or None."""
    m = re.search(r"[\[(<{]\s*([^\])>}]*?)\s*[\])>}]", name)
    return m.group(1).casefold() if m else None


def words(name: str) -> List[str]:
    """The words of a name, lower case: split at every character that is not a letter or a
    digit and where camelCase changes case ('magX' -> mag, x); units in brackets left out."""
    return [w.casefold() for w in _WORD.findall(_UNIT.sub(" ", name))]
