"""A README's generated sections, ``<!-- NAME:begin -->`` ... ``<!-- NAME:end -->``:
checked before a run, replaced after it."""

from __future__ import annotations

from pathlib import Path

from dampath.errors import ScenarioError


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def check_readme(readme: Path, name: str = "bench", what: str = "readme") -> None:
    """``readme`` must be a UTF-8 text file holding a section ``<!-- NAME:begin -->`` ...
    ``<!-- NAME:end -->`` (in that order) and be writable; else a ScenarioError naming it
    as ``what``."""
    begin, end = _markers(name)
    where = f"{what} {str(readme)!r}"
    if not readme.is_file():
        raise ScenarioError(f"{where} is not a file" if readme.exists() else f"{where} is missing")
    try:
        content = readme.read_text(encoding="utf-8")
        with open(readme, "r+b"):  # opened for writing, nothing written
            pass
    except UnicodeDecodeError:
        raise ScenarioError(f"{where} is not UTF-8 text") from None
    except OSError as exc:
        raise ScenarioError(f"{where} cannot be written: {exc.strerror}") from None
    if not (begin in content and end in content.split(begin, 1)[1]):
        raise ScenarioError(f"{where} has no section {begin} ... {end} to update")


def replace_section(readme: Path, text: str, name: str = "bench") -> None:
    """Put ``text`` between the README's ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``."""
    begin, end = _markers(name)
    content = readme.read_text(encoding="utf-8")
    if begin in content and end in content:
        head, rest = content.split(begin, 1)
        readme.write_text(f"{head}{begin}\n{text}\n{end}{rest.split(end, 1)[1]}", "utf-8")
