"""Numbers as the report and the README show them."""

from __future__ import annotations

import html
import math

import numpy as np

__all__ = ["fmt", "power_of_ten"]

_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075"
                                            "\u2076\u2077\u2078\u2079")


def power_of_ten(text: str) -> str:
    """A number Python writes with an exponent, as a reader writes it: ``"5.3e-05"`` as
    ``5.3×10⁻⁵``; text without an exponent unchanged."""
    if "e" not in text:
        return text
    m, e = text.split("e")
    return f"{m}\u00d710{str(int(e)).translate(_SUPERSCRIPT)}"


def fmt(v, digits: int = 4, escape: bool = True) -> str:
    """A readable number: thousands separated, ``digits`` significant, no exponent for
    the magnitudes of this study (exponent below 1e-4 only); anything else as text
    (HTML-escaped unless ``escape`` is False: the report's template escapes itself)."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if not isinstance(v, (int, float, np.integer, np.floating)):
        return html.escape(str(v)) if escape else str(v)
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}".replace(",", "\u202f")
    v = float(v)
    a = abs(v)
    if a == 0:
        return "0"
    if a >= 1000:
        return f"{v:,.0f}".replace(",", "\u202f")
    if a < 1e-4:  # 5.3e-05 as 5.3×10⁻⁵
        return power_of_ten(f"{v:.1e}")
    dec = max(0, digits - 1 - int(math.floor(math.log10(a))))
    return f"{v:.{dec}f}"
